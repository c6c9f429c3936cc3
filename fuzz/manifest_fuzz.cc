// Batch manifests (jointdq run --manifest joints.csv).
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "pipeline/inspect.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  const auto path = WriteScratch("joints.csv", AsText(data, size));
  try {
    (void)jointdq::pipeline::ReadManifest(path, jointdq::pipeline::InspectOptions{});
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
