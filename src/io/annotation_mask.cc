#include "io/annotation_mask.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/image_header.h"

namespace jointdq {
namespace {

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// Scanline fill at pixel centres (even-odd rule): a pixel is damage when its centre lies inside
// the outline, with pixel edges at integer coordinates (as VIA and COCO draw them), so a polygon
// covers exactly its area in pixels up to the boundary's discretisation.
void FillPolygon(const Polygon2d& poly, cv::Mat& mask) {
  const size_t n = poly.size();
  std::vector<double> xs;
  for (int y = 0; y < mask.rows; ++y) {
    const double cy = y + 0.5;
    xs.clear();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d& b = poly[(i + 1) % n];
      if ((a.y() <= cy) != (b.y() <= cy)) {
        xs.push_back(a.x() + (cy - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
    }
    std::sort(xs.begin(), xs.end());
    auto* row = mask.ptr<std::uint8_t>(y);
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      // Pixel x is inside when xs[k] <= x + 0.5 < xs[k + 1].
      const int x0 = std::max(0, static_cast<int>(std::ceil(xs[k] - 0.5)));
      const int x1 = std::min(mask.cols, static_cast<int>(std::ceil(xs[k + 1] - 0.5)));
      for (int x = x0; x < x1; ++x) row[x] = 255;
    }
  }
}

}  // namespace

cv::Mat ReadDamageMask(const AnnotatedImage& a, cv::Size image_size) {
  cv::Mat mask = cv::Mat::zeros(image_size, CV_8U);
  if (a.expected_width > 0 && a.expected_height > 0) {
    const cv::Size stated(a.expected_width, a.expected_height);
    const cv::Size swapped(a.expected_height, a.expected_width);
    if (stated != image_size && swapped != image_size) {
      throw FileError(a.image, "the annotations say " + SizeText(stated) + " but the image is " +
                                   SizeText(image_size));
    }
  }
  if (!a.mask.empty()) {
    CheckImageSize(a.mask);
    cv::Mat m = cv::imread(a.mask.string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw FileError(a.mask, "cannot read the mask image");
    if (m.size() != image_size) {
      throw FileError(a.mask, "mask is " + SizeText(m.size()) + " but its image " +
                                  a.image.string() + " is " + SizeText(image_size));
    }
    cv::compare(m, 0, mask, cv::CMP_GT);
  }
  constexpr double kTolerancePx = 2.0;
  for (size_t k = 0; k < a.polygons.size(); ++k) {
    for (const Eigen::Vector2d& p : a.polygons[k]) {
      if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || p.x() < -kTolerancePx ||
          p.y() < -kTolerancePx || p.x() > image_size.width + kTolerancePx ||
          p.y() > image_size.height + kTolerancePx) {
        throw FileError(a.image, "damage polygon " + std::to_string(k + 1) + " has a point (" +
                                     std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                                     ") outside the " + SizeText(image_size) + " image");
      }
    }
    FillPolygon(a.polygons[k], mask);
  }
  for (const RunLengthMask& rle : a.rles) {
    if (rle.height != image_size.height || rle.width != image_size.width) {
      throw FileError(a.image, "an RLE mask is " + std::to_string(rle.width) + "x" +
                                   std::to_string(rle.height) + " but the image is " +
                                   SizeText(image_size));
    }
    const size_t total = static_cast<size_t>(rle.height) * rle.width;
    size_t pos = 0;
    bool value = false;
    for (std::uint32_t run : rle.counts) {
      if (pos + run > total) throw FileError(a.image, "an RLE mask is longer than its image");
      if (value) {
        for (size_t i = pos; i < pos + run; ++i) {
          const int x = static_cast<int>(i / rle.height), y = static_cast<int>(i % rle.height);
          mask.at<std::uint8_t>(y, x) = 255;  // COCO RLE is column-major
        }
      }
      pos += run;
      value = !value;
    }
  }
  return mask;
}

}  // namespace jointdq
