#include "core/allocator.h"

#include <sys/resource.h>

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc

// AddressSanitizer replaces malloc with its own allocator, which ignores these settings.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define JOINTDQ_TUNE_GLIBC_MALLOC 1
#include <malloc.h>
#endif

namespace jointdq {

bool KeepFreedMemoryForReuse() {
#if defined(JOINTDQ_TUNE_GLIBC_MALLOC)
  // Every block comes from the heap, however large (by default blocks over 128 kB to 32 MB are
  // mapped on their own and unmapped when freed), so a frame's or a training step's buffers are
  // reused rather than mapped, zeroed by the kernel and unmapped again each time.
  constexpr int kMmapMax = 0;
  // Free memory at the top of the heap is returned to the kernel only beyond 1 GiB, and each
  // growth of the heap asks for 64 MiB more than needed, so that the next frame needs no call.
  constexpr int kTrimThresholdBytes = 1 << 30;
  constexpr int kTopPadBytes = 64 << 20;
  return mallopt(M_MMAP_MAX, kMmapMax) == 1 &&
         mallopt(M_TRIM_THRESHOLD, kTrimThresholdBytes) == 1 &&
         mallopt(M_TOP_PAD, kTopPadBytes) == 1;
#else
  return false;
#endif
}

void ReturnFreedMemory() {
#if defined(JOINTDQ_TUNE_GLIBC_MALLOC)
  malloc_trim(0);
#endif
}

double PeakResidentMegabytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // kB on Linux
}

}  // namespace jointdq
