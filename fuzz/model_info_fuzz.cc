// A model file's description (jointdq_meta): what jointdq segment, train --init-from and run
// read before any weight.
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "segment/model_info.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    (void)jointdq::segment::ModelInfoFromDescription(jointdq::fuzz::AsText(data, size), "model.pt");
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
