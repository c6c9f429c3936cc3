#include "reconstruct/plane_sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"
#include "reconstruct/dense_internal.h"

namespace jointdq::reconstruct {

int AutoWindowCells(double cell, double window_mm) {
  const double n = window_mm / cell;
  const int odd = 2 * static_cast<int>(std::lround((n - 1) / 2)) + 1;
  return std::clamp(odd, 5, 7);
}

namespace detail {
namespace {

constexpr float kOutside = -1000.f;  // warp border value: any blend with it is below -10
// Costs of the groove's cost volume are stored as 16-bit integers: the mean pairwise products
// (about NCC, in [-1, 1] but for a few cells) and the too-few-views -2, times this (a 10^-4
// step, far below the sweep's noise; the conversion saturates beyond +-3.27).
constexpr double kCost16 = 10000;

cv::Mat Box(const cv::Mat& m, int window) {
  cv::Mat out;
  cv::boxFilter(m, out, CV_32F, cv::Size(window, window), cv::Point(-1, -1), true,
                cv::BORDER_REFLECT);
  return out;
}

struct SweepView {
  cv::Mat gray;  // CV_32F, undistorted, downscaled, locally normalised (zero mean, unit variance)
  Eigen::Matrix3d K;
  Pose pose;
};

// The grey of frame `path`; of a frame written turned, its input picture's grey turned alike.
cv::Mat ReadSweepGrey(const std::filesystem::path& path, const FrameOrientation* orientation) {
  if (orientation == nullptr || !orientation->rewritten) {
    return cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  }
  const cv::Mat stored = cv::imread(orientation->source.string(),
                                    cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION);
  if (stored.empty()) throw FileError(orientation->source, "cannot read the image");
  return ApplyTurn(stored, orientation->turn);
}

SweepView LoadSweepView(const std::filesystem::path& path, const FrameOrientation* orientation,
                        const CameraIntrinsics& full, const Pose& pose, int max_size) {
  const cv::Mat img = ReadSweepGrey(path, orientation);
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

// Photo-consistency of the views on the plane z = h: the views' locally normalised pictures are
// warped onto the plane and their mean pairwise product, averaged over the window, approximates
// their mean pairwise NCC. -2 where fewer than min_views see the cell.
// One cost map per window in `windows`: CV_32F for the first, CV_16S (x kCost16) for the rest.
std::vector<cv::Mat> PlaneCost(const std::vector<SweepView>& views, const cv::Size& grid, double x0,
                               double y0, double cell, double h, const std::vector<int>& windows,
                               int min_views) {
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
  const cv::Mat too_few = count < min_views;
  std::vector<cv::Mat> costs;
  for (size_t k = 0; k < windows.size(); ++k) {
    cv::Mat cost = Box(pair, windows[k]);
    cost.setTo(-2.0, too_few);
    if (k > 0) cost.convertTo(cost, CV_16S, kCost16);
    costs.push_back(std::move(cost));
  }
  return costs;
}

// The frames `ids` as sweep views, loaded in parallel.
std::vector<SweepView> LoadSweepViews(const DenseInput& in, const std::vector<int>& ids,
                                      const DenseOptions& o) {
  std::vector<SweepView> views(ids.size());
  ParallelFor(static_cast<int>(ids.size()), o.threads, [&](int i) {
    const int f = ids[static_cast<size_t>(i)];
    views[static_cast<size_t>(i)] = LoadSweepView(
        in.frames[static_cast<size_t>(f)],
        in.orientation.empty() ? nullptr : &in.orientation[static_cast<size_t>(f)],
        in.cameras.ForFrame(f), *in.cam_from_world[static_cast<size_t>(f)], o.sweep_image_size);
  });
  return views;
}

// The automatic grid cell: 0.75 x the median ground pixel of the views.
double GroundPixelCell(const std::vector<SweepView>& views) {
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
  return 0.75 * Percentile(gsd, 0.5);
}

// The part of the slab the grid covers, world units.
struct Extent {
  double x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
};

// The 1st-99th percentile extent of the sparse points (in |y| <= band when band > 0).
Extent SparseExtent(const std::vector<Eigen::Vector3d>& points, double band) {
  std::vector<double> xs, ys;
  for (const auto& p : points) {
    if (band > 0 && std::abs(p.y()) > band) continue;
    xs.push_back(p.x());
    ys.push_back(p.y());
  }
  if (xs.size() < 10) throw InputError("dense surface: fewer than 10 sparse points in the band");
  Extent e;
  e.x_lo = Percentile(xs, 0.01);
  e.x_hi = Percentile(xs, 0.99);
  e.y_lo = Percentile(ys, 0.01);
  e.y_hi = Percentile(ys, 0.99);
  if (band > 0) {
    e.y_lo = std::max(e.y_lo, -band);
    e.y_hi = std::min(e.y_hi, band);
  }
  return e;
}

// Crops `e` to where at least min_views sweep views see the slab (z = 0), on a coarse grid.
void CropToCoverage(const std::vector<SweepView>& views, double cell, int min_views, Extent& e) {
  const double coarse = std::max(cell * 4, (e.x_hi - e.x_lo + e.y_hi - e.y_lo) / 2000);
  const cv::Size cg(static_cast<int>((e.x_hi - e.x_lo) / coarse) + 2,
                    static_cast<int>((e.y_hi - e.y_lo) / coarse) + 2);
  cv::Mat seen = cv::Mat::zeros(cg, CV_32F), one;
  for (const SweepView& v : views) {
    cv::warpPerspective(
        cv::Mat::ones(v.gray.size(), CV_32F), one, PlaneHomography(v, e.x_lo, e.y_lo, coarse, 0.0),
        cg, cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
    seen += one;
  }
  std::vector<cv::Point> covered;
  cv::findNonZero(seen >= min_views, covered);
  if (covered.empty())
    throw InputError("dense surface: no part of the slab is seen by enough views");
  const cv::Rect box = cv::boundingRect(covered);
  const double nx_lo = e.x_lo + (box.x - 1) * coarse, ny_lo = e.y_lo + (box.y - 1) * coarse;
  e.x_hi = std::min(e.x_hi, e.x_lo + (box.x + box.width + 1) * coarse);
  e.y_hi = std::min(e.y_hi, e.y_lo + (box.y + box.height + 1) * coarse);
  e.x_lo = std::max(e.x_lo, nx_lo);
  e.y_lo = std::max(e.y_lo, ny_lo);
}

// The grid over `e` into r (cell, window, x0, y0, grid size); the cell grows to keep the grid
// within 3 million cells.
void LayGrid(const Extent& e, double cell, const DenseOptions& o, DenseResult& r) {
  constexpr double kMaxCells = 3.0e6;
  const double area_cells = (e.x_hi - e.x_lo) * (e.y_hi - e.y_lo) / (cell * cell);
  if (area_cells > kMaxCells) cell *= std::sqrt(area_cells / kMaxCells);
  r.cell = cell;
  r.window = o.window > 0 ? o.window : AutoWindowCells(cell, o.window_mm);
  r.x0 = e.x_lo;
  r.y0 = e.y_lo;
  r.grid_width = std::max(2, static_cast<int>(std::ceil((e.x_hi - e.x_lo) / cell)) + 1);
  r.grid_height = std::max(2, static_cast<int>(std::ceil((e.y_hi - e.y_lo) / cell)) + 1);
}

// The heights swept into r (z_min, z_max, z_step): the sparse points' range inside `e`, plus a
// margin. Returns the number of planes.
int LayHeights(const std::vector<Eigen::Vector3d>& points, const Extent& e, const DenseOptions& o,
               DenseResult& r) {
  std::vector<double> zs;
  for (const auto& p : points) {
    if (p.x() >= e.x_lo && p.x() <= e.x_hi && p.y() >= e.y_lo && p.y() <= e.y_hi) {
      zs.push_back(p.z());
    }
  }
  const double cell = r.cell;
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
  return std::min(2000, static_cast<int>(std::ceil((r.z_max - r.z_min) / r.z_step)) + 1);
}

// The cost of every plane, one plane per work item; sets r.groove_window.
CostVolumes Sweep(const std::vector<SweepView>& views, int planes, const DenseOptions& o,
                  DenseResult& r) {
  // The sawcut groove is found in a height map of its own window when that differs: a 5-cell
  // window measures the groove up to 2 mm wider than it is (joint 7206: 7.99 mm against a true
  // 6.19, 5.99 at 7 cells) and the wider groove takes the damage beside it out of the JDI.
  r.groove_window = o.groove_window > 0 ? o.groove_window : r.window;
  std::vector<int> windows{r.window};
  if (r.groove_window != r.window) windows.push_back(r.groove_window);
  const cv::Size grid(r.grid_width, r.grid_height);
  CostVolumes cost;
  cost.matching.resize(static_cast<size_t>(planes));
  if (windows.size() > 1) cost.groove.resize(static_cast<size_t>(planes));
  ParallelFor(planes, o.threads, [&](int z) {
    std::vector<cv::Mat> c =
        PlaneCost(views, grid, r.x0, r.y0, r.cell, r.z_min + z * r.z_step, windows, o.min_views);
    cost.matching[static_cast<size_t>(z)] = std::move(c[0]);
    if (c.size() > 1) cost.groove[static_cast<size_t>(z)] = std::move(c[1]);
  });
  return cost;
}

// The best height per cell of a cost volume (planes z_min + i z_step; cell type T, costs x
// `scale`), refined by a parabola; cells whose best cost is below min_ncc are NaN.
// `best_score` (CV_32F) is optional.
template <typename T>
cv::Mat BestHeights(const std::vector<cv::Mat>& cost, double scale, const DenseResult& r,
                    double min_ncc, cv::Mat* best_score) {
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
      if (b < 0 || best < min_ncc) continue;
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
  return height;
}

}  // namespace

CostVolumes PlaneSweep(const DenseInput& in, const std::vector<int>& sweep_ids,
                       const DenseOptions& o, DenseResult& r) {
  const std::vector<SweepView> views = LoadSweepViews(in, sweep_ids, o);
  r.sweep_views = static_cast<int>(views.size());
  // Grid: cell from the ground pixel, extent from the sparse points (and the band).
  const double cell = o.cell > 0 ? o.cell : GroundPixelCell(views);
  Extent extent = SparseExtent(in.sparse_points, o.band);
  CropToCoverage(views, cell, o.min_views, extent);
  LayGrid(extent, cell, o, r);
  const int planes = LayHeights(in.sparse_points, extent, o, r);
  return Sweep(views, planes, o, r);
}

void SurfaceHeights(CostVolumes cost, const DenseOptions& o, DenseResult& r) {
  r.height = BestHeights<float>(cost.matching, 1.0, r, o.min_ncc, &r.score);
  cost.matching.clear();
  r.filled_cells += FilterHeights(r.height, r.cell, o);
  if (!cost.groove.empty()) {
    r.groove_height = BestHeights<std::int16_t>(cost.groove, kCost16, r, o.min_ncc, nullptr);
    cost.groove.clear();
    FilterHeights(r.groove_height, r.cell, o);
  }
}

}  // namespace detail
}  // namespace jointdq::reconstruct
