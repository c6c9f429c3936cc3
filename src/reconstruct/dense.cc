#include "reconstruct/dense.h"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/error.h"
#include "core/parallel.h"
#include "io/image_files.h"

namespace jointdq::reconstruct {

void DenseOptions::Check() const {
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v)) throw InputError(fmt::format("{} must be >= 0", name));
  };
  non_negative(cell, "--cell-mm");
  non_negative(band, "--band-mm");
  non_negative(z_step, "dense height step");
  non_negative(z_margin, "dense height margin");
  non_negative(max_depth, "--max-depth-mm");
  non_negative(smooth_cells, "--smooth-cells");
  if (!(smooth_range_cells > 0)) throw InputError("dense smoothing height sigma must be > 0");
  if (sweep_views < 2) throw InputError("--sweep-views must be at least 2");
  if (sweep_image_size < 64)
    throw InputError("--sweep-image-size: the dense sweep image size must be >= 64 px");
  if (window != 0 && (window < 3 || window % 2 == 0))
    throw InputError("--ncc-window: the NCC window must be odd and >= 3, or 0 (automatic)");
  if (groove_window != 0 && (groove_window < 3 || groove_window % 2 == 0)) {
    throw InputError(
        "--groove-ncc-window: the groove's NCC window must be odd and >= 3, or 0 (the matching "
        "window)");
  }
  if (!(window_mm > 0) || !std::isfinite(window_mm)) {
    throw InputError("the dense window's width in mm must be > 0");
  }
  if (min_views < 2) throw InputError("dense min views must be at least 2");
  if (!(min_ncc > -1 && min_ncc < 1)) throw InputError("dense min NCC must be in (-1, 1)");
  if (fill_passes < 0 || color_views < 0 || max_hole_cells < 0) {
    throw InputError("dense counts must be >= 0");
  }
  if (threads < 1) throw InputError("threads must be at least 1");
}

std::vector<std::filesystem::path> MatchByStem(const std::vector<std::filesystem::path>& frames,
                                               const std::filesystem::path& dir,
                                               const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw FileError(dir, "no such folder of " + what + " pictures");
  }
  std::map<std::string, std::filesystem::path> by_stem;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    if (!IsImageFile(entry.path())) continue;
    by_stem.emplace(entry.path().stem().string(), entry.path());
  }
  std::vector<std::filesystem::path> out;
  out.reserve(frames.size());
  for (const auto& f : frames) {
    auto it = by_stem.find(f.stem().string());
    if (it == by_stem.end()) {
      throw FileError(dir, fmt::format("has no {} picture for frame {} (expected {}.png)", what,
                                       f.filename().string(), f.stem().string()));
    }
    out.push_back(it->second);
  }
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr float kOutside = -1000.f;  // warp border value: any blend with it is below -10
// Costs of the groove's cost volume are stored as 16-bit integers: the mean pairwise products
// (about NCC, in [-1, 1] but for a few cells) and the too-few-views -2, times this (a 10^-4
// step, far below the sweep's noise; the conversion saturates beyond +-3.27).
constexpr double kCost16 = 10000;

cv::Mat Box(const cv::Mat& m, int window);

struct SweepView {
  cv::Mat gray;  // CV_32F, undistorted, downscaled, locally normalised (zero mean, unit variance)
  Eigen::Matrix3d K;
  Pose pose;
};

SweepView LoadSweepView(const std::filesystem::path& path, const CameraIntrinsics& full,
                        const Pose& pose, int max_size) {
  const cv::Mat img = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw FileError(path, "cannot read the image");
  if (img.cols != full.width || img.rows != full.height) {
    throw FileError(path, "has another size than the reconstruction's frames");
  }
  const double factor = std::min(1.0, static_cast<double>(max_size) / std::max(img.cols, img.rows));
  cv::Mat small = img;
  CameraIntrinsics k = full;
  if (factor < 1) {
    const cv::Size size(static_cast<int>(std::lround(img.cols * factor)),
                        static_cast<int>(std::lround(img.rows * factor)));
    cv::resize(img, small, size, 0, 0, cv::INTER_AREA);
    k = full.Scaled(static_cast<double>(size.width) / img.cols);
  }
  cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  if (k.k1 != 0 || k.k2 != 0) {
    cv::Mat undistorted;
    cv::undistort(small, undistorted, K, cv::Mat(std::vector<double>{k.k1, k.k2, 0, 0}), K);
    small = undistorted;
  }
  SweepView v;
  cv::Mat g;
  small.convertTo(g, CV_32F, 1.0 / 255.0);
  // Local normalisation over 7 px; the floor on the deviation (2 grey levels) keeps flat,
  // noisy patches from looking textured.
  const cv::Mat mean = Box(g, 7);
  const cv::Mat var = Box(g.mul(g), 7) - mean.mul(mean);
  cv::Mat dev;
  cv::sqrt(cv::max(var, 0.0) + (2.0 / 255) * (2.0 / 255), dev);
  cv::divide(g - mean, dev, v.gray);
  v.K << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  v.pose = pose;
  return v;
}

// Image pixel of grid cell (u, v) on the plane z = h: H * (u, v, 1).
cv::Matx33d PlaneHomography(const SweepView& v, double x0, double y0, double cell, double h) {
  const Eigen::Matrix3d R = v.pose.linear();
  const Eigen::Vector3d t = v.pose.translation();
  Eigen::Matrix3d A;
  A.col(0) = cell * R.col(0);
  A.col(1) = cell * R.col(1);
  A.col(2) = x0 * R.col(0) + y0 * R.col(1) + h * R.col(2) + t;
  const Eigen::Matrix3d H = v.K * A;
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = H(r, c);
  return m;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

std::vector<int> EvenlySpread(const std::vector<int>& items, int count) {
  if (count <= 0 || static_cast<int>(items.size()) <= count) return items;
  std::vector<int> out;
  for (int i = 0; i < count; ++i) {
    const double pos = (count == 1) ? 0.0 : i * (items.size() - 1.0) / (count - 1.0);
    out.push_back(items[static_cast<size_t>(std::lround(pos))]);
  }
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

cv::Mat Box(const cv::Mat& m, int window) {
  cv::Mat out;
  cv::boxFilter(m, out, CV_32F, cv::Size(window, window), cv::Point(-1, -1), true,
                cv::BORDER_REFLECT);
  return out;
}

// Photo-consistency of the views on the plane z = h: the views' locally normalised pictures are
// warped onto the plane and their mean pairwise product, averaged over the window, approximates
// their mean pairwise NCC. -2 where fewer than min_views see the cell.
// One cost map per window in `windows`: CV_32F for the first, CV_16S (x kCost16) for the rest.
std::vector<cv::Mat> PlaneCost(const std::vector<SweepView>& views, const cv::Size& grid, double x0,
                               double y0, double cell, double h, const std::vector<int>& windows,
                               const DenseOptions& o) {
  cv::Mat sum = cv::Mat::zeros(grid, CV_32F), sum2 = cv::Mat::zeros(grid, CV_32F);
  cv::Mat count = cv::Mat::zeros(grid, CV_32F);
  cv::Mat w;
  const int total = grid.area();
  for (const SweepView& v : views) {
    cv::warpPerspective(v.gray, w, PlaneHomography(v, x0, y0, cell, h), grid,
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                        cv::Scalar(kOutside));
    const float* pw = w.ptr<float>();
    float* ps = sum.ptr<float>();
    float* pq = sum2.ptr<float>();
    float* pc = count.ptr<float>();
    for (int i = 0; i < total; ++i) {
      const float x = pw[i];
      const bool in = x > -10.f;  // normalised values stay within about +-7
      ps[i] += in ? x : 0.f;
      pq[i] += in ? x * x : 0.f;
      pc[i] += in ? 1.f : 0.f;
    }
  }
  cv::Mat pair(grid, CV_32F);
  {
    const float* ps = sum.ptr<float>();
    const float* pq = sum2.ptr<float>();
    const float* pc = count.ptr<float>();
    float* pp = pair.ptr<float>();
    for (int i = 0; i < total; ++i) {
      const float c = pc[i];
      pp[i] = c >= 2 ? (ps[i] * ps[i] - pq[i]) / (c * (c - 1)) : 0.f;
    }
  }
  const cv::Mat too_few = count < o.min_views;
  std::vector<cv::Mat> costs;
  for (size_t k = 0; k < windows.size(); ++k) {
    cv::Mat cost = Box(pair, windows[k]);
    cost.setTo(-2.0, too_few);
    if (k > 0) cost.convertTo(cost, CV_16S, kCost16);
    costs.push_back(std::move(cost));
  }
  return costs;
}

// The best height per cell of a cost volume (planes z_min + i z_step; cell type T, costs x
// `scale`), refined by a parabola; cells whose best cost is below min_ncc are NaN. Then a 3x3
// median of the valid neighbours (isolated cells are dropped), hole filling, enclosed holes
// and the edge-preserving smoothing. `best_score` (CV_32F) and `filled` are optional.
template <typename T>
cv::Mat SurfaceHeights(const std::vector<cv::Mat>& cost, double scale, const DenseResult& r,
                       const DenseOptions& o, cv::Mat* best_score, int* filled_cells) {
  const cv::Size grid(r.grid_width, r.grid_height);
  const int planes = static_cast<int>(cost.size());
  const float inv = static_cast<float>(1 / scale);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat height(grid, CV_32F, cv::Scalar(nan));
  if (best_score) best_score->create(grid, CV_32F);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      auto at = [&](int z) {
        return inv * static_cast<float>(cost[static_cast<size_t>(z)].at<T>(y, x));
      };
      float best = -3;
      int b = -1;
      for (int z = 0; z < planes; ++z) {
        const float c = at(z);
        if (c > best) {
          best = c;
          b = z;
        }
      }
      if (best_score) best_score->at<float>(y, x) = best;
      if (b < 0 || best < o.min_ncc) continue;
      double offset = 0;
      if (b > 0 && b + 1 < planes) {
        const double cm = at(b - 1);
        const double cp = at(b + 1);
        const double denom = cm - 2.0 * best + cp;
        if (cm > -2 && cp > -2 && denom < 0)
          offset = std::clamp(0.5 * (cm - cp) / denom, -0.5, 0.5);
      }
      height.at<float>(y, x) = static_cast<float>(r.z_min + (b + offset) * r.z_step);
    }
  }

  cv::Mat filtered(grid, CV_32F, cv::Scalar(nan));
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
  height = filtered;
  int total_filled = 0;
  for (int pass = 0; pass < o.fill_passes; ++pass) {
    cv::Mat next = height.clone();
    int filled = 0;
    for (int y = 1; y + 1 < grid.height; ++y) {
      for (int x = 1; x + 1 < grid.width; ++x) {
        if (!std::isnan(height.at<float>(y, x))) continue;
        double sum = 0;
        int m = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const float v = height.at<float>(y + dy, x + dx);
            if (!std::isnan(v)) {
              sum += v;
              ++m;
            }
          }
        }
        if (m >= 5) {
          next.at<float>(y, x) = static_cast<float>(sum / m);
          ++filled;
        }
      }
    }
    height = next;
    total_filled += filled;
    if (filled == 0) break;
  }
  total_filled += FillEnclosedHoles(height, o.max_hole_cells);
  SmoothHeights(height, o.smooth_cells, o.smooth_range_cells * r.cell, o.threads);
  if (filled_cells) *filled_cells = total_filled;
  return height;
}

float SampleGrey(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  auto at = [&](int yy, int xx) { return m.at<float>(yy, xx); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) +
         fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1));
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
          double sum = 0;
          int m = 0;
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const float v = height.at<float>(p.y + dy, p.x + dx);
              if (!std::isnan(v)) {
                sum += v;
                ++m;
              }
            }
          }
          if (m > 0) {
            ring.push_back(p);
            values.push_back(static_cast<float>(sum / m));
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

int AutoWindowCells(double cell, double window_mm) {
  const double n = window_mm / cell;
  const int odd = 2 * static_cast<int>(std::lround((n - 1) / 2)) + 1;
  return std::clamp(odd, 5, 7);
}

DenseResult BuildDenseSurface(const DenseInput& in, const DenseOptions& o) {
  o.Check();
  DenseResult r;
  const size_t n = in.frames.size();
  if (in.cam_from_world.size() != n) throw InputError("dense: one pose per frame needed");
  if (!in.colors.empty() && in.colors.size() != n) throw InputError("dense: colours per frame");
  if (!in.probability.empty() && in.probability.size() != n) {
    throw InputError("dense: probability maps per frame");
  }
  std::vector<int> registered;
  for (size_t f = 0; f < n; ++f) {
    if (in.cam_from_world[f]) registered.push_back(static_cast<int>(f));
  }
  if (registered.size() < 2) throw InputError("dense surface: fewer than 2 registered frames");
  if (in.sparse_points.size() < 10) throw InputError("dense surface: fewer than 10 sparse points");

  // Sweep views.
  auto t0 = Clock::now();
  const std::vector<int> sweep_ids = EvenlySpread(registered, o.sweep_views);
  std::vector<SweepView> views(sweep_ids.size());
  ParallelFor(static_cast<int>(sweep_ids.size()), o.threads, [&](int i) {
    const int f = sweep_ids[static_cast<size_t>(i)];
    views[static_cast<size_t>(i)] =
        LoadSweepView(in.frames[static_cast<size_t>(f)], in.intrinsics,
                      *in.cam_from_world[static_cast<size_t>(f)], o.sweep_image_size);
  });
  r.sweep_views = static_cast<int>(views.size());

  // Grid: cell from the ground pixel, extent from the sparse points (and the band).
  double cell = o.cell;
  if (cell <= 0) {
    // The cell follows the frames at 960 px whatever the sweep's image size: finer sweep
    // images sharpen the matching on the same grid (1440 px measure a spall floor's relief
    // far closer to the truth than 960 px), they do not multiply the cells.
    std::vector<double> gsd;
    for (const SweepView& v : views) {
      const double height = CameraCenter(v.pose).z();
      const double at_960 = std::max(1.0, std::max(v.gray.cols, v.gray.rows) / 960.0);
      if (height > 0) gsd.push_back(height / v.K(0, 0) * at_960);
    }
    if (gsd.empty()) throw InputError("dense surface: no camera above the slab");
    cell = 0.75 * Percentile(gsd, 0.5);
  }
  std::vector<double> xs, ys;
  for (const auto& p : in.sparse_points) {
    if (o.band > 0 && std::abs(p.y()) > o.band) continue;
    xs.push_back(p.x());
    ys.push_back(p.y());
  }
  if (xs.size() < 10) throw InputError("dense surface: fewer than 10 sparse points in the band");
  double x_lo = Percentile(xs, 0.01), x_hi = Percentile(xs, 0.99);
  double y_lo = Percentile(ys, 0.01), y_hi = Percentile(ys, 0.99);
  if (o.band > 0) {
    y_lo = std::max(y_lo, -o.band);
    y_hi = std::min(y_hi, o.band);
  }
  // Crop to where at least min_views sweep views see the slab (z = 0), on a coarse grid.
  {
    const double coarse = std::max(cell * 4, (x_hi - x_lo + y_hi - y_lo) / 2000);
    const cv::Size cg(static_cast<int>((x_hi - x_lo) / coarse) + 2,
                      static_cast<int>((y_hi - y_lo) / coarse) + 2);
    cv::Mat seen = cv::Mat::zeros(cg, CV_32F), one;
    for (const SweepView& v : views) {
      cv::warpPerspective(
          cv::Mat::ones(v.gray.size(), CV_32F), one, PlaneHomography(v, x_lo, y_lo, coarse, 0.0),
          cg, cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
      seen += one;
    }
    std::vector<cv::Point> covered;
    cv::findNonZero(seen >= o.min_views, covered);
    if (covered.empty())
      throw InputError("dense surface: no part of the slab is seen by enough views");
    const cv::Rect box = cv::boundingRect(covered);
    const double nx_lo = x_lo + (box.x - 1) * coarse, ny_lo = y_lo + (box.y - 1) * coarse;
    x_hi = std::min(x_hi, x_lo + (box.x + box.width + 1) * coarse);
    y_hi = std::min(y_hi, y_lo + (box.y + box.height + 1) * coarse);
    x_lo = std::max(x_lo, nx_lo);
    y_lo = std::max(y_lo, ny_lo);
  }
  constexpr double kMaxCells = 3.0e6;
  const double area_cells = (x_hi - x_lo) * (y_hi - y_lo) / (cell * cell);
  if (area_cells > kMaxCells) cell *= std::sqrt(area_cells / kMaxCells);
  r.cell = cell;
  r.window = o.window > 0 ? o.window : AutoWindowCells(cell, o.window_mm);
  DenseOptions sweep_options = o;
  sweep_options.window = r.window;
  r.x0 = x_lo;
  r.y0 = y_lo;
  r.grid_width = std::max(2, static_cast<int>(std::ceil((x_hi - x_lo) / cell)) + 1);
  r.grid_height = std::max(2, static_cast<int>(std::ceil((y_hi - y_lo) / cell)) + 1);
  const cv::Size grid(r.grid_width, r.grid_height);

  // Heights: the sparse points' range inside the grid, plus a margin.
  std::vector<double> zs;
  for (const auto& p : in.sparse_points) {
    if (p.x() >= x_lo && p.x() <= x_hi && p.y() >= y_lo && p.y() <= y_hi) zs.push_back(p.z());
  }
  const double margin = o.z_margin > 0 ? o.z_margin : 8 * cell;
  r.z_step = o.z_step > 0 ? o.z_step : cell;
  r.z_min = Percentile(zs, 0.002) - margin;
  r.z_max = Percentile(zs, 0.998) + margin;
  if (o.max_depth > 0) r.z_min = -o.max_depth;  // the sparse points rarely reach a groove's bottom
  // A slab seen from above: outliers among the sparse points must not stretch the sweep (at
  // 0.5 mm cells: 60 mm down, 20 mm up).
  r.z_min = std::max(r.z_min, -120 * cell);
  r.z_max = std::min(r.z_max, 40 * cell);
  if (r.z_max <= r.z_min) r.z_max = r.z_min + 4 * r.z_step;
  const int planes =
      std::min(2000, static_cast<int>(std::ceil((r.z_max - r.z_min) / r.z_step)) + 1);

  // The sawcut groove is found in a height map of its own window when that differs: a 5-cell
  // window measures the groove up to 2 mm wider than it is (joint 7206: 7.99 mm against a true
  // 6.19, 5.99 at 7 cells) and the wider groove takes the damage beside it out of the JDI.
  r.groove_window = o.groove_window > 0 ? o.groove_window : r.window;
  std::vector<int> windows{r.window};
  if (r.groove_window != r.window) windows.push_back(r.groove_window);
  std::vector<cv::Mat> cost(static_cast<size_t>(planes)), groove_cost;
  if (windows.size() > 1) groove_cost.resize(static_cast<size_t>(planes));
  ParallelFor(planes, o.threads, [&](int z) {
    std::vector<cv::Mat> c =
        PlaneCost(views, grid, r.x0, r.y0, cell, r.z_min + z * r.z_step, windows, sweep_options);
    cost[static_cast<size_t>(z)] = std::move(c[0]);
    if (c.size() > 1) groove_cost[static_cast<size_t>(z)] = std::move(c[1]);
  });
  views.clear();
  r.seconds["sweep"] = Since(t0);

  // Best height per cell, parabola refinement, validity, median, hole filling, smoothing.
  t0 = Clock::now();
  cv::Mat best_score;
  int filled = 0;
  cv::Mat height = SurfaceHeights<float>(cost, 1.0, r, o, &best_score, &filled);
  cost.clear();
  r.score = best_score;
  r.filled_cells += filled;
  if (!groove_cost.empty()) {
    r.groove_height = SurfaceHeights<std::int16_t>(groove_cost, kCost16, r, o, nullptr, nullptr);
    groove_cost.clear();
  }
  r.height = height;

  // Mesh.
  ColoredMesh& mesh = r.mesh;
  cv::Mat index(grid, CV_32S, cv::Scalar(-1));
  double surface_top = -std::numeric_limits<double>::infinity();
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const float h = height.at<float>(y, x);
      if (std::isnan(h)) continue;
      index.at<int>(y, x) = static_cast<int>(mesh.positions.size());
      mesh.positions.emplace_back(r.x0 + x * cell, r.y0 + y * cell, h);
      surface_top = std::max(surface_top, static_cast<double>(h));
    }
  }
  r.valid_cells = static_cast<int>(mesh.positions.size()) - r.filled_cells;
  for (int y = 0; y + 1 < grid.height; ++y) {
    for (int x = 0; x + 1 < grid.width; ++x) {
      const int a = index.at<int>(y, x), b = index.at<int>(y, x + 1);
      const int c = index.at<int>(y + 1, x + 1), d = index.at<int>(y + 1, x);
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      auto u = [](int i) { return static_cast<std::uint32_t>(i); };
      mesh.triangles.push_back({u(a), u(b), u(c)});
      mesh.triangles.push_back({u(a), u(c), u(d)});
    }
  }
  r.seconds["surface"] = Since(t0);
  if (mesh.triangles.empty()) {
    r.warning =
        "dense surface: no part of the slab was matched in enough views (frames without "
        "texture or overlap?); no mesh.ply written";
    mesh = ColoredMesh{};
    return r;
  }

  // Colours and damage from the frames where each vertex is visible.
  t0 = Clock::now();
  const std::vector<int> color_ids = EvenlySpread(registered, o.color_views);
  const size_t nv = mesh.positions.size(), nc = color_ids.size();
  r.color_views = static_cast<int>(nc);
  std::vector<Rgb8> samples(nv * nc);
  std::vector<std::uint16_t> prob_samples(in.probability.empty() ? 0 : nv * nc);
  std::vector<std::uint8_t> seen(nv * nc, 0);
  auto visible = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& center) {
    const Eigen::Vector3d d = center - p;
    const double horizontal = std::hypot(d.x(), d.y());
    if (d.z() <= 0) return false;
    if (horizontal < cell) return true;
    const double rise = d.z() / horizontal;  // height gained per unit of horizontal travel
    for (double s = cell; s < horizontal; s += cell) {
      const double ray_z = p.z() + rise * s;
      if (ray_z > surface_top + cell) return true;
      const double x = p.x() + d.x() * s / horizontal, y = p.y() + d.y() * s / horizontal;
      const int gx = static_cast<int>(std::lround((x - r.x0) / cell));
      const int gy = static_cast<int>(std::lround((y - r.y0) / cell));
      if (gx < 0 || gy < 0 || gx >= grid.width || gy >= grid.height) return true;
      const float h = height.at<float>(gy, gx);
      if (!std::isnan(h) && h > ray_z + 0.5 * cell) return false;
    }
    return true;
  };
  ParallelFor(static_cast<int>(nc), o.threads, [&](int ci) {
    const size_t f = static_cast<size_t>(color_ids[static_cast<size_t>(ci)]);
    const std::filesystem::path& color_path = in.colors.empty() ? in.frames[f] : in.colors[f];
    const cv::Mat bgr = cv::imread(color_path.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) throw FileError(color_path, "cannot read the image");
    if (bgr.cols != in.intrinsics.width || bgr.rows != in.intrinsics.height) {
      throw FileError(color_path, fmt::format("is {}x{}, the frames {}x{}", bgr.cols, bgr.rows,
                                              in.intrinsics.width, in.intrinsics.height));
    }
    cv::Mat prob;
    if (!in.probability.empty()) {
      const cv::Mat raw = cv::imread(in.probability[f].string(), cv::IMREAD_ANYDEPTH);
      if (raw.empty() || raw.channels() != 1) {
        throw FileError(in.probability[f], "cannot read it as a grey probability map");
      }
      if (raw.cols != bgr.cols || raw.rows != bgr.rows) {
        throw FileError(in.probability[f], "has another size than its frame");
      }
      raw.convertTo(prob, CV_32F, raw.depth() == CV_16U ? 1.0 / 65535.0 : 1.0 / 255.0);
    }
    const Pose& pose = *in.cam_from_world[f];
    const Eigen::Vector3d center = CameraCenter(pose);
    for (size_t v = 0; v < nv; ++v) {
      const Eigen::Vector3d& p = mesh.positions[v];
      const Eigen::Vector3d pc = pose * p;
      if (pc.z() <= 0) continue;
      const Eigen::Vector2d uv = in.intrinsics.Project(pc);
      if (!(uv.x() >= 0 && uv.y() >= 0 && uv.x() <= bgr.cols - 1 && uv.y() <= bgr.rows - 1)) {
        continue;
      }
      if (!visible(p, center)) continue;
      // Nearest pixel: the colour-masked frames' red is categorical, a blend with the
      // neighbouring grey would be neither damage nor surface.
      const cv::Vec3b c = bgr.at<cv::Vec3b>(static_cast<int>(std::lround(uv.y())),
                                            static_cast<int>(std::lround(uv.x())));
      const size_t s = v * nc + static_cast<size_t>(ci);
      samples[s] = Rgb8{c[2], c[1], c[0]};
      if (!prob.empty()) {
        prob_samples[s] = static_cast<std::uint16_t>(
            std::lround(std::clamp(SampleGrey(prob, uv.x(), uv.y()), 0.f, 1.f) * 65535.f));
      }
      seen[s] = 1;
    }
  });
  // Each view's vote is weighted by how finely it resolves the surface there when
  // `color_weight_by_resolution`: pixels per mm^2 of a horizontal surface, cos(incidence) / d^2.
  std::vector<Eigen::Vector3d> centers(nc);
  for (size_t ci = 0; ci < nc; ++ci) {
    centers[ci] = CameraCenter(*in.cam_from_world[static_cast<size_t>(color_ids[ci])]);
  }
  mesh.colors.assign(nv, Rgb8{128, 128, 128});
  if (!in.probability.empty()) mesh.damage.assign(nv, 0.f);
  std::vector<std::pair<std::uint8_t, double>> channel[3];
  for (size_t v = 0; v < nv; ++v) {
    for (auto& c : channel) c.clear();
    double prob_sum = 0, weight_sum = 0;
    for (size_t ci = 0; ci < nc; ++ci) {
      const size_t s = v * nc + ci;
      if (!seen[s]) continue;
      const double w =
          o.color_weight_by_resolution ? ViewResolutionWeight(centers[ci], mesh.positions[v]) : 1;
      if (!(w > 0)) continue;
      channel[0].emplace_back(samples[s].r, w);
      channel[1].emplace_back(samples[s].g, w);
      channel[2].emplace_back(samples[s].b, w);
      weight_sum += w;
      if (!prob_samples.empty()) prob_sum += w * prob_samples[s] / 65535.0;
    }
    if (channel[0].empty() || !(weight_sum > 0)) continue;
    std::uint8_t rgb[3];
    for (int c = 0; c < 3; ++c) rgb[c] = WeightedMedian(channel[c]);
    mesh.colors[v] = Rgb8{rgb[0], rgb[1], rgb[2]};
    if (!mesh.damage.empty()) mesh.damage[v] = static_cast<float>(prob_sum / weight_sum);
  }
  r.seconds["colors"] = Since(t0);
  return r;
}

double ViewResolutionWeight(const Eigen::Vector3d& camera_center, const Eigen::Vector3d& point) {
  const Eigen::Vector3d d = camera_center - point;
  const double d2 = d.squaredNorm();
  if (!(d2 > 0) || d.z() <= 0) return 0;
  return d.z() / (d2 * std::sqrt(d2));
}

std::uint8_t WeightedMedian(std::vector<std::pair<std::uint8_t, double>>& samples) {
  if (samples.empty()) throw std::invalid_argument("WeightedMedian: no samples");
  std::sort(samples.begin(), samples.end());
  double total = 0;
  for (const auto& sample : samples) total += sample.second;
  double below = 0;
  for (const auto& [value, weight] : samples) {
    below += weight;
    if (below > 0.5 * total) return value;
  }
  return samples.back().first;
}

namespace {

struct GrooveColumn {
  int x;         // grid column
  int line_row;  // the row the joint line crosses it at
};

// A cell of the groove's cross-section: missing, or more than `rim` (< 0) off the slab.
bool InGroove(const cv::Mat& h, int x, int y, float rim) {
  const float v = h.at<float>(y, x);
  return std::isnan(v) || std::abs(v) >= -rim;
}

// Each rim of the groove's cross-section [lo, hi] (row offsets from the line, `start` inside it)
// measured again over the columns whose slab just beyond that rim is sound. Raveling and spalls
// hug the joint: where a column's rim is damaged its surface stays more than `rim` down past the
// sawcut's wall, so over all the columns the share "in the groove" falls off slowly outside the
// wall, and the half-way crossing lies up to a millimetre beyond it (joint 7203: 8.72 mm wide
// against 8.02). A column is sound beyond a rim when, from the second to the (1 + span)-th cell
// past it, all but one cell are reconstructed and within `rim` of the slab; the rim moves to
// where more than half the sound columns are still in the groove. One pass only: a second one,
// testing soundness from the new rim, keeps only the columns whose wall lies inside it and walks
// the rim inwards. A side with too few sound columns keeps its rim.
void MeasureRimsOverSoundColumns(const cv::Mat& h, const std::vector<GrooveColumn>& columns,
                                 float rim, int span, int start, int& lo, int& hi) {
  const size_t min_sound = std::max<size_t>(20, columns.size() / 10);
  const int lo_all = lo, hi_all = hi;
  for (const int side : {-1, 1}) {
    const int edge = side > 0 ? hi_all : lo_all;
    std::vector<GrooveColumn> sound;
    for (const GrooveColumn& column : columns) {
      int unsound = 0;
      for (int k = 2; k <= 1 + span; ++k) {
        const int y = column.line_row + edge + side * k;
        unsound += y < 0 || y >= h.rows || InGroove(h, column.x, y, rim);
      }
      if (unsound <= 1) sound.push_back(column);
    }
    if (sound.size() < min_sound) continue;
    auto mostly_in_groove = [&](int d) {
      size_t in = 0;
      for (const GrooveColumn& column : sound) {
        const int y = column.line_row + d;
        in += y >= 0 && y < h.rows && InGroove(h, column.x, y, rim);
      }
      return 2 * in > sound.size();
    };
    if (!mostly_in_groove(start)) continue;
    int e = start;
    while (e != edge + side && mostly_in_groove(e + side)) e += side;
    (side > 0 ? hi : lo) = e;
  }
}

}  // namespace

JointLine DetectJointLine(const DenseResult& dense, double depth, double max_width) {
  JointLine line;
  struct Candidate {
    Eigen::Vector2d point;  // groove centre in this column
    double width;           // rim to rim
    int column;
  };
  std::vector<Candidate> points;
  const cv::Mat& h = dense.groove_height.empty() ? dense.height : dense.groove_height;
  const float rim = static_cast<float>(-depth / 2);
  const int min_hole_cells = std::max(2, static_cast<int>(std::ceil(0.5 * depth / dense.cell)));
  int columns = 0;
  for (int x = 0; x < h.cols; ++x) {
    // Every run of cells below the rim level (or missing) between two cells back at slab level
    // is a groove candidate when it is no wider than a sawcut and either reaches `depth` below
    // the slab or is mostly missing: a deep, narrow groove often hides its floor and a wall
    // from most views, and beside a spall the floor may be the only part seen.
    bool any = false;
    int y = 0;
    while (y < h.rows) {
      const float v0 = h.at<float>(y, x);
      if (!std::isnan(v0) && v0 >= rim) {
        ++y;
        continue;
      }
      const int lo = y;
      int deep = 0, missing = 0;
      while (y < h.rows) {
        const float v = h.at<float>(y, x);
        if (!std::isnan(v) && v >= rim) break;
        if (std::isnan(v))
          ++missing;
        else if (v < -depth)
          ++deep;
        ++y;
      }
      const int hi = y - 1;
      if (lo == 0 || y == h.rows) continue;  // no rim inside the grid
      const int cells = hi - lo + 1;
      // Wider than a sawcut: a spall runs into the groove here and would pull the centre aside.
      if (cells * dense.cell > max_width) continue;
      if (deep == 0 && !(2 * missing >= cells && cells >= min_hole_cells)) continue;
      points.push_back(
          {Eigen::Vector2d(dense.x0 + x * dense.cell, dense.y0 + 0.5 * (lo + hi) * dense.cell),
           cells * dense.cell, x});
      any = true;
    }
    columns += any;
  }
  line.candidates = columns;
  if (points.size() < 20) return line;
  const double tol = 4 * dense.cell;
  std::uint64_t state = 88172645463325252ull;  // xorshift: deterministic
  auto next = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  // Support counts grid columns, not candidates: a column with a hole beside the groove must
  // not vote twice. Each agreeing column keeps its candidate nearest the line.
  auto inliers_of = [&](double slope, double offset) {
    std::vector<int> best_in_column(static_cast<size_t>(h.cols), -1);
    std::vector<double> residual(static_cast<size_t>(h.cols), 0);
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d& p = points[i].point;
      const double res = std::abs(p.y() - slope * p.x() - offset) / std::sqrt(1 + slope * slope);
      const size_t c = static_cast<size_t>(points[i].column);
      if (res < tol && (best_in_column[c] < 0 || res < residual[c])) {
        best_in_column[c] = static_cast<int>(i);
        residual[c] = res;
      }
    }
    std::vector<int> inliers;
    for (int i : best_in_column) {
      if (i >= 0) inliers.push_back(i);
    }
    return inliers;
  };
  std::vector<int> best;
  for (int it = 0; it < 500; ++it) {
    const auto& a = points[next() % points.size()].point;
    const auto& b = points[next() % points.size()].point;
    if (std::abs(b.x() - a.x()) < 20 * dense.cell) continue;
    const double slope = (b.y() - a.y()) / (b.x() - a.x());
    if (std::abs(slope) > 1) continue;  // x was already chosen along the joint
    std::vector<int> inliers = inliers_of(slope, a.y() - slope * a.x());
    if (inliers.size() > best.size()) best = std::move(inliers);
  }
  if (best.size() < 20 || best.size() < 0.3 * columns) return line;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i : best) {
    const auto& p = points[static_cast<size_t>(i)].point;
    sx += p.x();
    sy += p.y();
    sxx += p.x() * p.x();
    sxy += p.x() * p.y();
  }
  const double m = static_cast<double>(best.size());
  const double denom = m * sxx - sx * sx;
  if (denom <= 0) return line;
  line.slope = (m * sxy - sx * sy) / denom;
  line.offset = (sy - line.slope * sx) / m;
  line.support = static_cast<int>(best.size());
  // The groove's cross-section over the agreeing columns: at each offset across the line, the
  // share of columns whose cell there is missing or more than depth / 2 off the slab (inside a
  // deep groove the sweep also finds false heights, some at slab level or above it, which
  // split the groove into several candidates and move their centres). The groove is the run
  // of offsets around the line where more than half the columns say so; the line moves to its
  // centre and the width is its extent, across the line. This also ignores the few noisy
  // cells at a rim that would end one column's run early or late.
  const int reach = static_cast<int>(std::ceil(max_width / dense.cell));
  std::vector<GrooveColumn> agreeing;
  for (int i : best) {
    const int x = points[static_cast<size_t>(i)].column;
    const double y_line = line.slope * (dense.x0 + x * dense.cell) + line.offset;
    agreeing.push_back({x, static_cast<int>(std::lround((y_line - dense.y0) / dense.cell))});
  }
  std::vector<int> inside(static_cast<size_t>(2 * reach + 1), 0), seen(inside.size(), 0);
  for (const GrooveColumn& column : agreeing) {
    for (int d = -reach; d <= reach; ++d) {
      const int y = column.line_row + d;
      if (y < 0 || y >= h.rows) continue;
      ++seen[static_cast<size_t>(d + reach)];
      inside[static_cast<size_t>(d + reach)] += InGroove(h, column.x, y, rim);
    }
  }
  auto groove_at = [&](int d) {
    const size_t k = static_cast<size_t>(d + reach);
    return seen[k] > 0 && 2 * inside[k] > seen[k];
  };
  int start = 0;  // the groove offset nearest the line
  while (std::abs(start) <= reach && !groove_at(start)) start = start > 0 ? -start : 1 - start;
  std::vector<double> inlier_widths;
  if (std::abs(start) <= reach) {
    int lo = start, hi = start;
    while (lo - 1 >= -reach && groove_at(lo - 1)) --lo;
    while (hi + 1 <= reach && groove_at(hi + 1)) ++hi;
    if (lo > -reach && hi < reach) {  // bounded on both sides within max_width
      MeasureRimsOverSoundColumns(h, agreeing, rim, static_cast<int>(std::ceil(depth / dense.cell)),
                                  start, lo, hi);
      const double cos_angle = 1 / std::sqrt(1 + line.slope * line.slope);
      line.offset += 0.5 * (lo + hi) * dense.cell;
      inlier_widths.push_back((hi - lo + 1) * dense.cell * cos_angle);
    }
  }
  if (inlier_widths.empty()) {
    for (int i : best) inlier_widths.push_back(points[static_cast<size_t>(i)].width);
  }
  std::nth_element(inlier_widths.begin(), inlier_widths.begin() + inlier_widths.size() / 2,
                   inlier_widths.end());
  line.width = inlier_widths[inlier_widths.size() / 2];
  line.found = true;
  return line;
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

}  // namespace jointdq::reconstruct
