// VGG Image Annotator (VIA 1 and 2) JSON: jointdq train, jointdq evaluate-2d --gt.
#include "fuzz/annotations_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  jointdq::fuzz::ReadAndRasterise(data, size, "annotations.via.json", [](const auto& path) {
    return jointdq::ReadViaAnnotations(path);
  });
  return 0;
}
