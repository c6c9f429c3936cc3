// Training augmentation, reproducible from a seed: the paper's set (Gaussian blur with sigma
// 0.25 and up, brighten, darken, horizontal and vertical flips) plus random scale and crop,
// colour jitter, sensor noise and JPEG artefacts.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace jointdq::segment {

struct AugmentOptions {
  int crop_size = 384;                      // square training crops (px, at working resolution)
  double min_scale = 0.7, max_scale = 1.4;  // random rescale before cropping
  double damage_crop_probability = 0.6;     // centre crops on damage this often (imbalance)
  // Where a damage crop is centred: "pixel", a damage pixel drawn uniformly (large spalls are
  // drawn most often), or "region", a connected damage region drawn uniformly, then a pixel in
  // it (small spalls are seen as often as large ones).
  std::string damage_centre = "region";
  double blur_probability = 0.3;   // Gaussian blur, sigma in [0.25, 1.5]
  double brightness = 0.35;        // gain in [1 - b, 1 + b] (brighten / darken)
  double color_jitter = 0.08;      // per-channel gain in [1 - c, 1 + c]
  double noise_probability = 0.3;  // Gaussian noise, sigma up to 8 grey levels
  double jpeg_probability = 0.3;   // JPEG re-encoding at quality 30-90
  bool flips = true;               // horizontal and vertical
  // Appearance randomisation, this often per crop (0: never, the models up to v6): a camera
  // response (gamma 0.55-1.8), saturation from grey to 1.6x, a colour cast by channel mixing, and
  // a smooth illumination field (a ramp and a blob, +-35 %) - so a model cannot lean on the look
  // of one renderer's concrete and light.
  double appearance_probability = 0.0;
  void Check() const;
};

struct AugmentedSample {
  cv::Mat bgr;   // crop_size x crop_size, CV_8UC3
  cv::Mat mask;  // crop_size x crop_size, CV_8U, 0/255
};

// One augmented crop of (bgr, mask); the same seed gives the same crop.
[[nodiscard]] AugmentedSample Augment(const cv::Mat& bgr, const cv::Mat& mask,
                                      const AugmentOptions& options, std::uint64_t seed);

}  // namespace jointdq::segment
