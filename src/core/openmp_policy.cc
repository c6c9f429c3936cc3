#include "core/openmp_policy.h"

#include <unistd.h>

#include <cstdlib>

namespace jointdq {

void UseSleepingOpenMpThreads(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
#ifdef __linux__
  ::execv("/proc/self/exe", argv);  // returns only on failure
#else
  (void)argv;
#endif
}

}  // namespace jointdq
