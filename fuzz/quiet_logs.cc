// Linked into every harness: jointdq's warnings (a dropped face, a skipped frame) are expected
// for most fuzzed inputs and would only slow the fuzzer down.
#include <spdlog/spdlog.h>

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}
