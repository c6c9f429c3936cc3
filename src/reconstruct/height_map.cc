#include "reconstruct/height_map.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "core/parallel.h"
#include "reconstruct/dense_internal.h"

namespace jointdq::reconstruct {
namespace {

// The sum and count of the valid (non-NaN) heights of a neighbourhood.
struct ValidSum {
  double sum = 0;
  int count = 0;
  float Mean() const { return static_cast<float>(sum / count); }
};

// The valid cells among (x, y) and its 8 neighbours; (x, y) must not lie on the grid's edge.
ValidSum ValidNeighbours(const cv::Mat& height, int x, int y) {
  ValidSum n;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const float v = height.at<float>(y + dy, x + dx);
      if (!std::isnan(v)) {
        n.sum += v;
        ++n.count;
      }
    }
  }
  return n;
}

// Each valid cell becomes the median of the valid cells of its 3x3 neighbourhood (itself
// included); one with fewer than 4 is isolated and dropped.
cv::Mat MedianOfValidNeighbours(const cv::Mat& height) {
  const cv::Size grid = height.size();
  cv::Mat filtered(grid, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  float window[9];
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (std::isnan(height.at<float>(y, x))) continue;
      int m = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= grid.height || xx >= grid.width) continue;
          const float v = height.at<float>(yy, xx);
          if (!std::isnan(v)) window[m++] = v;
        }
      }
      if (m < 4) continue;
      std::nth_element(window, window + m / 2, window + m);
      filtered.at<float>(y, x) = window[m / 2];
    }
  }
  return filtered;
}

// Up to `passes` passes over the grid's interior, each filling the missing cells with at least
// 5 valid 8-neighbours with their mean; stops after a pass that fills none. Returns the number
// of cells filled.
int FillFromNeighbours(cv::Mat& height, int passes) {
  const cv::Size grid = height.size();
  int total_filled = 0;
  for (int pass = 0; pass < passes; ++pass) {
    cv::Mat next = height.clone();
    int filled = 0;
    for (int y = 1; y + 1 < grid.height; ++y) {
      for (int x = 1; x + 1 < grid.width; ++x) {
        if (!std::isnan(height.at<float>(y, x))) continue;
        const ValidSum n = ValidNeighbours(height, x, y);
        if (n.count >= 5) {
          next.at<float>(y, x) = n.Mean();
          ++filled;
        }
      }
    }
    height = next;
    total_filled += filled;
    if (filled == 0) break;
  }
  return total_filled;
}

}  // namespace

void SmoothHeights(cv::Mat& height, double sigma_cells, double range_sigma, int threads) {
  if (!(sigma_cells > 0) || !(range_sigma > 0)) return;
  const int radius = std::max(1, static_cast<int>(std::ceil(2 * sigma_cells)));
  const int w = height.cols, h = height.rows;
  std::vector<double> spatial;
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      spatial.push_back(std::exp(-(dx * dx + dy * dy) / (2 * sigma_cells * sigma_cells)));
    }
  }
  const double inv_range = 1 / (2 * range_sigma * range_sigma);
  cv::Mat out = height.clone();
  ParallelFor(h, threads, [&](int y) {
    for (int x = 0; x < w; ++x) {
      const float z = height.at<float>(y, x);
      if (std::isnan(z)) continue;
      double sum = 0, weight = 0;
      size_t k = 0;
      for (int dy = -radius; dy <= radius; ++dy) {
        for (int dx = -radius; dx <= radius; ++dx, ++k) {
          const int yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= h || xx >= w) continue;
          const float v = height.at<float>(yy, xx);
          if (std::isnan(v)) continue;
          const double d = v - z;
          const double wgt = spatial[k] * std::exp(-d * d * inv_range);
          sum += wgt * v;
          weight += wgt;
        }
      }
      out.at<float>(y, x) = static_cast<float>(sum / weight);
    }
  });
  height = out;
}

int FillEnclosedHoles(cv::Mat& height, int max_cells) {
  if (max_cells <= 0) return 0;
  const int w = height.cols, h = height.rows;
  cv::Mat seen(h, w, CV_8U, cv::Scalar(0));
  std::vector<cv::Point> patch, stack;
  int filled = 0;
  for (int y0 = 0; y0 < h; ++y0) {
    for (int x0 = 0; x0 < w; ++x0) {
      if (seen.at<std::uint8_t>(y0, x0) || !std::isnan(height.at<float>(y0, x0))) continue;
      patch.clear();
      stack.assign(1, cv::Point(x0, y0));
      seen.at<std::uint8_t>(y0, x0) = 1;
      bool touches_edge = false;
      while (!stack.empty()) {
        const cv::Point p = stack.back();
        stack.pop_back();
        patch.push_back(p);
        if (p.x == 0 || p.y == 0 || p.x == w - 1 || p.y == h - 1) touches_edge = true;
        const cv::Point next[4] = {{p.x + 1, p.y}, {p.x - 1, p.y}, {p.x, p.y + 1}, {p.x, p.y - 1}};
        for (const cv::Point& q : next) {
          if (q.x < 0 || q.y < 0 || q.x >= w || q.y >= h) continue;
          if (seen.at<std::uint8_t>(q) || !std::isnan(height.at<float>(q))) continue;
          seen.at<std::uint8_t>(q) = 1;
          stack.push_back(q);
        }
      }
      if (touches_edge || static_cast<int>(patch.size()) > max_cells) continue;
      // Ring by ring: a cell is filled once it has a valid 8-neighbour from an earlier ring.
      std::vector<cv::Point> left = patch, ring;
      std::vector<float> values;
      while (!left.empty()) {
        ring.clear();
        values.clear();
        std::vector<cv::Point> still;
        for (const cv::Point& p : left) {
          const ValidSum n = ValidNeighbours(height, p.x, p.y);
          if (n.count > 0) {
            ring.push_back(p);
            values.push_back(n.Mean());
          } else {
            still.push_back(p);
          }
        }
        if (ring.empty()) break;  // cannot happen for an enclosed patch; guards the loop
        for (size_t k = 0; k < ring.size(); ++k) height.at<float>(ring[k]) = values[k];
        filled += static_cast<int>(ring.size());
        left.swap(still);
      }
    }
  }
  return filled;
}

void CropToBand(ColoredMesh& mesh, double band) {
  std::vector<std::int64_t> remap(mesh.positions.size(), -1);
  ColoredMesh out;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (std::abs(mesh.positions[i].y()) > band) continue;
    remap[i] = static_cast<std::int64_t>(out.positions.size());
    out.positions.push_back(mesh.positions[i]);
    out.colors.push_back(mesh.colors[i]);
    if (!mesh.damage.empty()) out.damage.push_back(mesh.damage[i]);
  }
  for (const Triangle& t : mesh.triangles) {
    if (remap[t[0]] < 0 || remap[t[1]] < 0 || remap[t[2]] < 0) continue;
    out.triangles.push_back({static_cast<std::uint32_t>(remap[t[0]]),
                             static_cast<std::uint32_t>(remap[t[1]]),
                             static_cast<std::uint32_t>(remap[t[2]])});
  }
  mesh = std::move(out);
}

namespace detail {

int FilterHeights(cv::Mat& height, double cell, const DenseOptions& o) {
  height = MedianOfValidNeighbours(height);
  int filled = FillFromNeighbours(height, o.fill_passes);
  filled += FillEnclosedHoles(height, o.max_hole_cells);
  SmoothHeights(height, o.smooth_cells, o.smooth_range_cells * cell, o.threads);
  return filled;
}

void HeightGridMesh(DenseResult& r) {
  const cv::Mat& height = r.height;
  const double cell = r.cell;
  ColoredMesh& mesh = r.mesh;
  cv::Mat index(height.size(), CV_32S, cv::Scalar(-1));
  for (int y = 0; y < height.rows; ++y) {
    for (int x = 0; x < height.cols; ++x) {
      const float h = height.at<float>(y, x);
      if (std::isnan(h)) continue;
      index.at<int>(y, x) = static_cast<int>(mesh.positions.size());
      mesh.positions.emplace_back(r.x0 + x * cell, r.y0 + y * cell, h);
    }
  }
  r.valid_cells = static_cast<int>(mesh.positions.size()) - r.filled_cells;
  // Two triangles per grid square whose four corners are valid.
  for (int y = 0; y + 1 < height.rows; ++y) {
    for (int x = 0; x + 1 < height.cols; ++x) {
      const int a = index.at<int>(y, x), b = index.at<int>(y, x + 1);
      const int c = index.at<int>(y + 1, x + 1), d = index.at<int>(y + 1, x);
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      auto u = [](int i) { return static_cast<std::uint32_t>(i); };
      mesh.triangles.push_back({u(a), u(b), u(c)});
      mesh.triangles.push_back({u(a), u(c), u(d)});
    }
  }
}

}  // namespace detail
}  // namespace jointdq::reconstruct
