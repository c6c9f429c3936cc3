#include "segment/augment.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "core/error.h"

namespace jointdq::segment {
namespace {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(engine_() >> 11) / 9007199254740992.0);
  }
  bool Chance(double p) { return Uniform(0, 1) < p; }
  int Index(int n) { return static_cast<int>(engine_() % static_cast<std::uint64_t>(n)); }

 private:
  std::mt19937_64 engine_;
};

// See AugmentOptions::appearance_probability. `f` is CV_32FC3 in grey levels (0-255, may exceed).
void RandomiseAppearance(cv::Mat& f, Random& rng) {
  cv::Mat unit = cv::max(f, 0.0) / 255.0;
  // Colour cast and saturation: each output channel a mix of the grey level and a slightly mixed
  // colour, so hues move a little and saturation spans grey to vivid.
  const double saturation = rng.Chance(0.15) ? 0.0 : rng.Uniform(0.3, 1.6);
  cv::Matx33f mix;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const double colour = (r == c ? 1.0 : rng.Uniform(-0.08, 0.12)) * saturation;
      mix(r, c) = static_cast<float>(colour + (1 - saturation) * 0.333);
    }
  }
  cv::transform(unit, unit, mix);
  // Illumination: a linear ramp across the crop times a broad Gaussian blob.
  const int w = f.cols, h = f.rows;
  cv::Mat field(h, w, CV_32F);
  const double gx = rng.Uniform(-0.35, 0.35), gy = rng.Uniform(-0.35, 0.35);
  const double bx = rng.Uniform(0, w), by = rng.Uniform(0, h);
  const double bs = rng.Uniform(0.3, 1.0) * std::max(w, h), ba = rng.Uniform(-0.3, 0.3);
  for (int y = 0; y < h; ++y) {
    float* row = field.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const double ramp = 1 + gx * (x / double(w) - 0.5) + gy * (y / double(h) - 0.5);
      const double d2 = ((x - bx) * (x - bx) + (y - by) * (y - by)) / (bs * bs);
      row[x] = static_cast<float>(std::max(0.2, ramp * (1 + ba * std::exp(-d2))));
    }
  }
  cv::Mat field3;
  cv::merge(std::vector<cv::Mat>{field, field, field}, field3);
  unit = unit.mul(field3);
  // Camera response.
  unit = cv::max(unit, 0.0);
  cv::pow(unit, rng.Uniform(0.55, 1.8), unit);
  f = unit * 255.0;
}

}  // namespace

void AugmentOptions::Check() const {
  if (crop_size < 32 || crop_size % 32 != 0)
    throw InputError("--crop must be a multiple of 32, at least 32");
  if (!(min_scale > 0) || max_scale < min_scale)
    throw InputError("invalid augmentation scale range");
  if (damage_centre != "pixel" && damage_centre != "region")
    throw InputError("--damage-crops must be pixel or region");
  if (!(appearance_probability >= 0 && appearance_probability <= 1))
    throw InputError("--appearance must be between 0 and 1");
}

AugmentedSample Augment(const cv::Mat& bgr, const cv::Mat& mask, const AugmentOptions& o,
                        std::uint64_t seed) {
  Random rng(seed);
  const double scale = std::exp(rng.Uniform(std::log(o.min_scale), std::log(o.max_scale)));
  // Crop window in the source image that maps to crop_size at this scale.
  const int window = std::max(8, static_cast<int>(std::lround(o.crop_size / scale)));
  int x0, y0;
  std::vector<cv::Point> damage;
  if (rng.Chance(o.damage_crop_probability)) {
    if (o.damage_centre == "region") {
      cv::Mat labels;
      const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
      if (n > 1) cv::findNonZero(labels == 1 + rng.Index(n - 1), damage);
    } else {
      cv::findNonZero(mask, damage);
    }
  }
  if (!damage.empty()) {
    const cv::Point c = damage[rng.Index(static_cast<int>(damage.size()))];
    x0 = c.x - window / 2 + static_cast<int>(rng.Uniform(-0.3, 0.3) * window);
    y0 = c.y - window / 2 + static_cast<int>(rng.Uniform(-0.3, 0.3) * window);
  } else {
    x0 = static_cast<int>(rng.Uniform(0, std::max(1, bgr.cols - window + 1)));
    y0 = static_cast<int>(rng.Uniform(0, std::max(1, bgr.rows - window + 1)));
  }
  x0 = std::clamp(x0, std::min(0, bgr.cols - window), std::max(0, bgr.cols - window));
  y0 = std::clamp(y0, std::min(0, bgr.rows - window), std::max(0, bgr.rows - window));
  // Affine map source -> crop (scale + offset); outside the image is mirrored, so no hard edges.
  cv::Mat affine = (cv::Mat_<double>(2, 3) << scale, 0, -x0 * scale, 0, scale, -y0 * scale);
  AugmentedSample out;
  const cv::Size crop(o.crop_size, o.crop_size);
  cv::warpAffine(bgr, out.bgr, affine, crop, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  cv::warpAffine(mask, out.mask, affine, crop, cv::INTER_NEAREST, cv::BORDER_REFLECT_101);

  if (o.flips) {
    if (rng.Chance(0.5)) {
      cv::flip(out.bgr, out.bgr, 1);
      cv::flip(out.mask, out.mask, 1);
    }
    if (rng.Chance(0.5)) {
      cv::flip(out.bgr, out.bgr, 0);
      cv::flip(out.mask, out.mask, 0);
    }
  }
  if (rng.Chance(o.blur_probability)) {
    const double sigma = rng.Uniform(0.25, 1.5);
    cv::GaussianBlur(out.bgr, out.bgr, cv::Size(0, 0), sigma);
  }
  // Brighten / darken, contrast and per-channel colour gains in one pass.
  const double gain = rng.Uniform(1 - o.brightness, 1 + o.brightness);
  const double contrast = rng.Uniform(0.8, 1.2);
  cv::Mat f;
  out.bgr.convertTo(f, CV_32FC3);
  const cv::Scalar mean = cv::mean(f);
  std::vector<cv::Mat> channels;
  cv::split(f, channels);
  for (int c = 0; c < 3; ++c) {
    const double g = gain * rng.Uniform(1 - o.color_jitter, 1 + o.color_jitter);
    channels[c] = ((channels[c] - mean[c]) * contrast + mean[c]) * g;
  }
  cv::merge(channels, f);
  if (rng.Chance(o.appearance_probability)) RandomiseAppearance(f, rng);
  if (rng.Chance(o.noise_probability)) {
    cv::Mat noise(f.size(), CV_32FC3);
    cv::RNG cv_rng(static_cast<std::uint64_t>(rng.Uniform(0, 1e12)));
    cv_rng.fill(noise, cv::RNG::NORMAL, 0.0, rng.Uniform(1.0, 8.0));
    f += noise;
  }
  f.convertTo(out.bgr, CV_8UC3);  // saturates
  if (rng.Chance(o.jpeg_probability)) {
    std::vector<std::uint8_t> buf;
    cv::imencode(".jpg", out.bgr, buf,
                 {cv::IMWRITE_JPEG_QUALITY, static_cast<int>(rng.Uniform(30, 90))});
    out.bgr = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
  return out;
}

}  // namespace jointdq::segment
