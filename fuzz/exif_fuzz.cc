// EXIF focal length and orientation of a photo in an image folder (jointdq reconstruct / run;
// the focal length without --intrinsics). The input is the whole picture file.
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "reconstruct/exif.h"
#include "reconstruct/orientation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  const auto path = WriteScratch("photo.jpg", AsText(data, size));
  (void)jointdq::reconstruct::FocalFromExif(path, 4032, 3024);  // no exception is allowed here
  try {
    (void)jointdq::reconstruct::ReadExifOrientation(path);  // a tag outside 1-8 is refused
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
