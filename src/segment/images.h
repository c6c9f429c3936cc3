// Images and masks for segmentation: reading (EXIF orientation honoured), ground-truth masks
// from annotations, the working-resolution convention and conversion to network input tensors.
#pragma once

#include <torch/types.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "io/annotation_mask.h"  // ReadDamageMask, with the annotations
#include "io/annotations.h"

namespace jointdq::segment {

// Reads an image as 8-bit BGR (grey and 16-bit images are converted; EXIF orientation is
// applied). Throws InputError naming the file if it is missing or cannot be decoded.
[[nodiscard]] cv::Mat ReadImageBgr(const std::filesystem::path& path);

// The size an image is processed at: longer side = working_size, aspect kept.
[[nodiscard]] cv::Size WorkingSize(cv::Size image_size, int working_size);

// BGR 8-bit images of one size -> N x 3 x H x W float tensor (RGB, normalised), zero-padded at
// the right and bottom to multiples of 32.
[[nodiscard]] torch::Tensor ToInputTensor(const std::vector<cv::Mat>& bgr_images);

// Masks (CV_8U, non-zero = damage) of one size -> N x 1 x H x W float {0, 1}, padded like images.
[[nodiscard]] torch::Tensor ToTargetTensor(const std::vector<cv::Mat>& masks);

[[nodiscard]] inline int PadTo32(int v) { return (v + 31) / 32 * 32; }

}  // namespace jointdq::segment
