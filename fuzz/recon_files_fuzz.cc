// The reconstruction stage's record, cameras.json and recon.json, as a re-run reads it back.
// The input holds cameras.json, then recon.json (fuzz_input.h, kPartSeparator).
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "reconstruct/reconstruct.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  const auto parts = SplitParts(AsText(data, size), 2);
  WriteScratch("cameras.json", parts[0]);
  WriteScratch("recon.json", parts[1]);
  try {
    (void)jointdq::reconstruct::ReadReconstructResult(ScratchDir());
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
