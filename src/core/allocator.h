// Process-wide memory allocator settings for jointdq's commands.
#pragma once

namespace jointdq {

// Keeps memory that the process frees for its own reuse instead of handing it back to the
// kernel at once. The network allocates and frees buffers of tens of MB per layer; with glibc's
// defaults each one is mapped on its own, unmapped when freed, and its pages are faulted in and
// zeroed again on the next frame or training step, which cost more system time than the
// convolutions themselves (segment stage: 1.08 s per 1920x1080 frame at batch 4, 0.25 s with
// these settings; training at 1024 px: 51.6 s for 40 steps of 8 crops and their validation, 25.4
// s with them). Peak memory grows somewhat (a 50-frame `jointdq run`: 2.0 -> 2.8 GB). Call once at
// start-up, before any thread starts. A no-op where the C library is not glibc, and under
// AddressSanitizer. Returns whether the settings were applied.
bool KeepFreedMemoryForReuse();

}  // namespace jointdq
