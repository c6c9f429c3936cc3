// Process-wide memory allocator settings for jointdq's commands.
#pragma once

namespace jointdq {

// Keeps memory that the process frees for its own reuse instead of handing it back to the
// kernel at once. The network allocates and frees buffers of tens of MB per layer; with glibc's
// defaults each one is mapped on its own, unmapped when freed, and its pages are faulted in and
// zeroed again on the next frame or training step, which cost more system time than the
// convolutions themselves (segment stage: 1.08 s per 1920x1080 frame at batch 4, 0.25 s with
// these settings; training at 1024 px: 51.6 s for 40 steps of 8 crops and their validation, 25.4
// s with them). What each step keeps adds up unless it is handed back between steps
// (ReturnFreedMemory): a 50-frame `jointdq run` peaked at 2.98 GB, 1.66 GB with it. Call once at
// start-up, before any thread starts. A no-op where the C library is not glibc, and under
// AddressSanitizer. Returns whether the settings were applied.
bool KeepFreedMemoryForReuse();

// Hands the memory the process has freed back to the kernel now (glibc's malloc_trim), which
// KeepFreedMemoryForReuse otherwise keeps. For the end of a step whose buffers the next step
// does not reuse (the network's after segmentation, the features after structure from motion):
// the peak of a run is then the largest step's, not the sum of what each kept. A no-op where
// KeepFreedMemoryForReuse is.
void ReturnFreedMemory();

// The most memory the process has held resident so far, in MB (getrusage's ru_maxrss); 0 where
// it cannot be read.
double PeakResidentMegabytes();

}  // namespace jointdq
