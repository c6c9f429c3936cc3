// Ground-truth damage masks from annotations (io/annotations.h): polygons, COCO RLE and mask
// images rasterised at an image's size, for training and for scoring against the truth.
#pragma once

#include <opencv2/core.hpp>

#include "io/annotations.h"

namespace jointdq {

// The ground-truth damage mask (CV_8U, 0/255) of `annotated` for an image of `image_size`.
// Throws InputError naming the file for a polygon outside the image, a mask or RLE of another
// size, an RLE longer than its image, or an unreadable mask.
[[nodiscard]] cv::Mat ReadDamageMask(const AnnotatedImage& annotated, cv::Size image_size);

}  // namespace jointdq
