#include "report/top_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace jointdq::report {
namespace {

constexpr int kMarginPx = 16;
constexpr int kScaleBandPx = 44;  // below the mesh: the scale bar and its label, at 1200 px wide

// A round length (1, 2 or 5 x 10^k mm) close to `target_mm`.
double NiceLength(double target_mm) {
  const double power = std::pow(10.0, std::floor(std::log10(target_mm)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * power <= target_mm) return m * power;
  }
  return power;
}

// The scale bar and its label grow with the image so they stay legible when it is shrunk to a
// page's width.
double ScaleBarSize(int cols) { return std::clamp(cols / 1200.0, 1.0, 3.0); }

void DrawScaleBar(cv::Mat& image, double px_per_mm, int top) {
  const double size = ScaleBarSize(image.cols);
  const auto px = [&](double v) { return static_cast<int>(std::lround(v * size)); };
  const int width_px = image.cols - 2 * kMarginPx;
  const double length_mm = NiceLength(std::max(width_px / px_per_mm / 4.0, 1e-3));
  const int length_px = std::max(1, static_cast<int>(std::lround(length_mm * px_per_mm)));
  const int x0 = kMarginPx, y = top + px(12);
  const cv::Scalar black(0, 0, 0);
  cv::rectangle(image, {x0, y}, {x0 + length_px, y + px(5)}, black, cv::FILLED);
  cv::line(image, {x0, y - px(4)}, {x0, y + px(9)}, black, px(1));
  cv::line(image, {x0 + length_px, y - px(4)}, {x0 + length_px, y + px(9)}, black, px(1));
  char label[64];
  std::snprintf(label, sizeof label, "%g mm", length_mm);
  cv::putText(image, label, {x0 + length_px + px(8), y + px(9)}, cv::FONT_HERSHEY_SIMPLEX,
              0.5 * size, black, px(1), cv::LINE_AA);
}

}  // namespace

cv::Mat RenderTopView(const ColoredMesh& mesh_mm, const std::vector<std::uint8_t>& face_is_damage,
                      double px_per_mm, double window_x_from_mm, double window_x_to_mm) {
  ValidateMesh(mesh_mm, "top view");
  if (!face_is_damage.empty() && face_is_damage.size() != mesh_mm.num_triangles()) {
    throw InputError("top view: " + std::to_string(face_is_damage.size()) + " damage flags for " +
                     std::to_string(mesh_mm.num_triangles()) + " faces");
  }
  if (!(px_per_mm > 0) || !std::isfinite(px_per_mm)) {
    throw InputError("top view: pixels per mm must be positive");
  }

  Eigen::Vector3d lo = mesh_mm.positions.front(), hi = lo;
  for (const Eigen::Vector3d& p : mesh_mm.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double extent_mm = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  if (extent_mm * px_per_mm > kTopViewMaxPixels) px_per_mm = kTopViewMaxPixels / extent_mm;
  const int mesh_cols = static_cast<int>(std::ceil((hi.x() - lo.x()) * px_per_mm)) + 1;
  const int mesh_rows = static_cast<int>(std::ceil((hi.y() - lo.y()) * px_per_mm)) + 1;
  const int cols = std::max(mesh_cols, 240) + 2 * kMarginPx;
  const int rows =
      mesh_rows + 2 * kMarginPx + static_cast<int>(std::lround(kScaleBandPx * ScaleBarSize(cols)));

  cv::Mat image(rows, cols, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat depth(rows, cols, CV_32F, cv::Scalar(-std::numeric_limits<float>::infinity()));
  // Pixel (col, row) centre <-> mesh (x, y).
  const auto to_px = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d(kMarginPx + (p.x() - lo.x()) * px_per_mm,
                           kMarginPx + (hi.y() - p.y()) * px_per_mm);
  };

  for (size_t f = 0; f < mesh_mm.num_triangles(); ++f) {
    const Triangle& t = mesh_mm.triangles[f];
    const Eigen::Vector2d a = to_px(mesh_mm.positions[t[0]]);
    const Eigen::Vector2d b = to_px(mesh_mm.positions[t[1]]);
    const Eigen::Vector2d c = to_px(mesh_mm.positions[t[2]]);
    const double area2 = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area2) < 1e-12) continue;  // vertical faces are invisible from above
    const double za = mesh_mm.positions[t[0]].z(), zb = mesh_mm.positions[t[1]].z(),
                 zc = mesh_mm.positions[t[2]].z();

    cv::Vec3b bgr;
    if (!face_is_damage.empty() && face_is_damage[f]) {
      bgr = {0, 255, 0};
    } else {
      int r = 0, g = 0, bl = 0;
      for (std::uint32_t v : t) {
        r += mesh_mm.colors[v].r;
        g += mesh_mm.colors[v].g;
        bl += mesh_mm.colors[v].b;
      }
      bgr = {static_cast<uchar>((bl + 1) / 3), static_cast<uchar>((g + 1) / 3),
             static_cast<uchar>((r + 1) / 3)};
    }

    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(cols - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(rows - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int row = y0; row <= y1; ++row) {
      for (int col = x0; col <= x1; ++col) {
        const Eigen::Vector2d p(col + 0.5, row + 0.5);
        // Barycentric weights; a pixel centre on an edge belongs to both faces.
        const double wa = ((b - p).x() * (c - p).y() - (b - p).y() * (c - p).x()) / area2;
        const double wb = ((c - p).x() * (a - p).y() - (c - p).y() * (a - p).x()) / area2;
        const double wc = 1.0 - wa - wb;
        constexpr double kEps = -1e-9;
        if (wa < kEps || wb < kEps || wc < kEps) continue;
        const float z = static_cast<float>(wa * za + wb * zb + wc * zc);
        float& best = depth.at<float>(row, col);
        if (z >= best) {
          best = z;
          image.at<cv::Vec3b>(row, col) = bgr;
        }
      }
    }
  }

  // The measured window: the mesh beyond it dimmed, its ends as lines.
  const int mesh_bottom = kMarginPx + mesh_rows;
  for (double x_mm : {window_x_from_mm, window_x_to_mm}) {
    if (!std::isfinite(x_mm)) continue;
    const bool before = x_mm == window_x_from_mm;
    const int col = static_cast<int>(std::lround(kMarginPx + (x_mm - lo.x()) * px_per_mm));
    const int c0 = std::clamp(before ? 0 : col, 0, cols),
              c1 = std::clamp(before ? col : cols, 0, cols);
    for (int row = 0; row < mesh_bottom && row < rows; ++row) {
      for (int c = c0; c < c1; ++c) {
        if (std::isinf(depth.at<float>(row, c))) continue;
        cv::Vec3b& px = image.at<cv::Vec3b>(row, c);
        for (int k = 0; k < 3; ++k) px[k] = static_cast<uchar>(128 + px[k] / 3);
      }
    }
    if (col >= 0 && col < cols) {
      const int thick = std::max(1, static_cast<int>(std::lround(2 * ScaleBarSize(cols))));
      cv::line(image, {col, kMarginPx}, {col, mesh_bottom}, cv::Scalar(40, 40, 40), thick);
    }
  }
  DrawScaleBar(image, px_per_mm, kMarginPx + mesh_rows + 8);
  return image;
}

std::string EncodePng(const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) {
    throw InputError("PNG encoding: the image is empty or not 8-bit");
  }
  return {bytes.begin(), bytes.end()};
}

}  // namespace jointdq::report
