// COCO JSON, polygons and RLE (compressed strings and count lists): jointdq train,
// jointdq evaluate-2d --gt.
#include "fuzz/annotations_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  jointdq::fuzz::ReadAndRasterise(data, size, "annotations.coco.json", [](const auto& path) {
    return jointdq::ReadCocoAnnotations(path);
  });
  return 0;
}
