// Process-wide memory allocator settings for jointdq's commands.
#pragma once

namespace jointdq {

// Keeps memory that the process frees for its own reuse instead of handing it back to the
// kernel at once. The network's forward pass allocates and frees buffers of tens of MB per layer;
// with glibc's defaults each one is unmapped when freed and its pages are faulted in (zeroed) again
// on the next frame, which cost more system time than the convolutions themselves (segment stage:
// 1.08 s per 1920x1080 frame instead of 0.3 s). Call once at start-up, before any thread starts.
// A no-op where the C library is not glibc, and under AddressSanitizer. Returns whether the
// settings were applied.
bool KeepFreedMemoryForReuse();

}  // namespace jointdq
