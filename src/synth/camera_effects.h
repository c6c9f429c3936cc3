// What a phone camera does to the radiance reaching it: auto exposure with per-frame changes,
// white balance, vignetting, optical and motion blur, sensor noise, tone curve and JPEG.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/renderer.h"

namespace jointdq::synth {

struct CameraEffects {
  double exposure_bias = 1.0;    // multiplies the auto exposure (per-frame changes)
  double white_balance_r = 1.0;  // gains on red and blue relative to green
  double white_balance_b = 1.0;
  double vignetting = 0.25;      // brightness loss in the corners, 0..1
  double optical_blur_px = 0.6;  // Gaussian sigma
  double motion_blur_px = 0.0;   // length of the linear motion blur
  double motion_angle_rad = 0.0;
  double noise = 0.01;   // sensor noise sigma at mid grey (fraction of full scale)
  int jpeg_quality = 0;  // 1..100 to pass the frame through JPEG; 0 to skip
  std::uint64_t noise_seed = 0;
};

// What the auto exposure meters: the log-average luminance of `frame` (every 4th pixel of every
// 4th row); the exposure maps it to mid grey, times CameraEffects::exposure_bias.
[[nodiscard]] double AutoExposureKey(const RenderedFrame& frame);

// The 8-bit RGB picture (3 bytes per pixel, row-major) a phone makes of `frame`.
[[nodiscard]] std::vector<std::uint8_t> ApplyCameraEffects(const RenderedFrame& frame,
                                                           const CameraEffects& effects);

}  // namespace jointdq::synth
