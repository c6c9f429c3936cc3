// EXIF focal length of a photo in an image folder (jointdq reconstruct / run without
// --intrinsics). The input is the whole picture file.
#include "fuzz/fuzz_input.h"
#include "reconstruct/exif.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  const auto path = WriteScratch("photo.jpg", AsText(data, size));
  (void)jointdq::reconstruct::FocalFromExif(path, 4032, 3024);  // no exception is allowed here
  return 0;
}
