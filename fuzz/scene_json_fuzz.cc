// A rendered sweep's scene.json (jointdq demo's reuse check, the validation tools).
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "synth/sweep_record.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  WriteScratch("scene.json", AsText(data, size));
  try {
    (void)jointdq::synth::ReadSweepRecord(ScratchDir());
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
