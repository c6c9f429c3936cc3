// --intrinsics files: a K.txt camera matrix or intrinsics JSON. The first byte picks the file
// name (even: K.txt, odd: intrinsics.json); the rest is the file.
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "reconstruct/camera_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  if (size == 0) return 0;
  const auto path =
      WriteScratch(data[0] % 2 == 0 ? "K.txt" : "intrinsics.json", AsText(data + 1, size - 1));
  try {
    (void)jointdq::reconstruct::ReadIntrinsicsFile(path);
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
