#include "synth/camera_effects.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "synth/random.h"

namespace jointdq::synth {
namespace {

inline float ToSrgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
}

// Nearly Gaussian noise (sum of four uniforms, unit variance) from a per-pixel hash: independent
// of thread order.
inline float HashNormal(std::uint64_t seed, std::int64_t a, std::int64_t b) {
  const std::uint64_t h = Hash3(seed, a, b);
  const float sum =
      static_cast<float>((h & 0xffff) + ((h >> 16) & 0xffff) + ((h >> 32) & 0xffff) + (h >> 48)) *
      (1.0f / 65536.0f);
  return (sum - 2.0f) * 1.7320508f;
}

}  // namespace

double AutoExposureKey(const RenderedFrame& frame) {
  const int w = frame.width, h = frame.height;
  double log_sum = 0;
  size_t count = 0;
  for (int y = 0; y < h; y += 4) {
    const float* row = frame.rgb.data() + static_cast<size_t>(y) * w * 3;
    for (int x = 0; x < w; x += 4) {
      const float lum = 0.2126f * row[3 * x] + 0.7152f * row[3 * x + 1] + 0.0722f * row[3 * x + 2];
      log_sum += std::log(1e-4 + lum);
      ++count;
    }
  }
  return std::exp(log_sum / std::max<size_t>(1, count));
}

std::vector<std::uint8_t> ApplyCameraEffects(const RenderedFrame& frame, const CameraEffects& e) {
  const int w = frame.width, h = frame.height;
  // Auto exposure: the log-average luminance maps to mid grey.
  const float gain = static_cast<float>(0.2 / AutoExposureKey(frame) * e.exposure_bias);
  const float wb[3] = {static_cast<float>(e.white_balance_r), 1.0f,
                       static_cast<float>(e.white_balance_b)};
  // Tone curve (highlight roll-off, then sRGB encoding) as a table over the exposed signal.
  constexpr int kLut = 4096;
  constexpr float kLutMax = 16.0f;
  static const std::vector<float> lut = [] {
    std::vector<float> t(kLut + 1);
    for (int i = 0; i <= kLut; ++i) {
      const float v = kLutMax * i / kLut;
      t[i] = ToSrgb(1.25f * v * (1 + v / 16.0f) / (1 + v));
    }
    return t;
  }();
  cv::Mat img(h, w, CV_32FC3);
  const float cx = (w - 1) / 2.0f, cy = (h - 1) / 2.0f;
  const float inv_r2 = 1.0f / (cx * cx + cy * cy);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < h; ++y) {
    const float* in = frame.rgb.data() + static_cast<size_t>(y) * w * 3;
    float* out = img.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const float r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) * inv_r2;
      const float vig = 1.0f - static_cast<float>(e.vignetting) * r2 * (0.6f + 0.4f * r2);
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(in[3 * x + c] * gain * wb[c] * vig, 0.0f, kLutMax);
        const float f = v * (kLut / kLutMax);
        const int i = std::min(kLut - 1, static_cast<int>(f));
        out[3 * x + c] = lut[i] + (lut[i + 1] - lut[i]) * (f - i);
      }
    }
  }
  // Blur after the tone curve, as the phone's processing sees it: edges stay where they are.
  if (e.optical_blur_px > 0.05) {
    cv::GaussianBlur(img, img, cv::Size(0, 0), e.optical_blur_px, e.optical_blur_px,
                     cv::BORDER_REFLECT);
  }
  if (e.motion_blur_px >= 1.0) {
    const int size = static_cast<int>(std::ceil(e.motion_blur_px)) | 1;
    cv::Mat kernel = cv::Mat::zeros(size, size, CV_32F);
    const double c = (size - 1) / 2.0;
    const int steps = 4 * size;
    for (int s = 0; s <= steps; ++s) {
      const double t = (static_cast<double>(s) / steps - 0.5) * e.motion_blur_px;
      const int x = static_cast<int>(std::lround(c + t * std::cos(e.motion_angle_rad)));
      const int y = static_cast<int>(std::lround(c + t * std::sin(e.motion_angle_rad)));
      kernel.at<float>(std::clamp(y, 0, size - 1), std::clamp(x, 0, size - 1)) += 1.0f;
    }
    kernel /= cv::sum(kernel)[0];
    cv::filter2D(img, img, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  }
  std::vector<std::uint8_t> out(static_cast<size_t>(w) * h * 3);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < h; ++y) {
    const float* row = img.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        float s = row[3 * x + c];
        // Shot noise grows with the signal, read noise does not.
        const float sigma =
            static_cast<float>(e.noise) * (0.4f + 0.8f * std::sqrt(std::max(0.0f, s)));
        s += sigma * HashNormal(e.noise_seed + c, x, y);
        out[(static_cast<size_t>(y) * w + x) * 3 + c] =
            static_cast<std::uint8_t>(std::clamp(std::lround(s * 255.0f), 0L, 255L));
      }
    }
  }
  if (e.jpeg_quality > 0) {
    cv::Mat rgb(h, w, CV_8UC3, out.data()), bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, std::clamp(e.jpeg_quality, 1, 100)});
    cv::Mat decoded = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
  }
  return out;
}

}  // namespace jointdq::synth
