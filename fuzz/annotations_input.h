// The VIA and COCO harnesses: the annotation file beside a 16 x 12 picture, a.png, that the
// seeds refer to, so a file that names it gets past the reader into the mask rasteriser.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "io/annotation_mask.h"
#include "io/annotations.h"

namespace jointdq::fuzz {

inline constexpr int kPictureWidth = 16, kPictureHeight = 12;

template <typename Reader>
void ReadAndRasterise(const uint8_t* data, size_t size, const char* name, Reader read) {
  static const bool picture = cv::imwrite((ScratchDir() / "a.png").string(),
                                          cv::Mat(kPictureHeight, kPictureWidth, CV_8UC3));
  (void)picture;
  const auto path = WriteScratch(name, AsText(data, size));
  try {
    for (const AnnotatedImage& a : read(path)) {
      (void)ReadDamageMask(a, {kPictureWidth, kPictureHeight});
    }
  } catch (const InputError&) {
  }
}

}  // namespace jointdq::fuzz
