// The steps of BuildDenseSurface (dense.cc) as it calls them, and what they hand each other.
// Internal to src/reconstruct: the public functions of each step are in its own header
// (plane_sweep.h, height_map.h, view_fusion.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "reconstruct/dense.h"

namespace jointdq::reconstruct::detail {

// The sweep's photo-consistency: one cost map per plane z = r.z_min + i r.z_step, i < planes.
struct CostVolumes {
  std::vector<cv::Mat> matching;  // CV_32F, averaged over DenseResult::window cells
  // Averaged over DenseResult::groove_window cells when that differs from the matching window,
  // CV_16S to halve the memory of a second volume (plane_sweep.cc: kCost16); else empty.
  std::vector<cv::Mat> groove;
};

// Step 1 (plane_sweep.cc): loads the frames `sweep_ids` as sweep views, lays the grid and the
// height range into `r` (cell, window, groove_window, x0, y0, grid size, z range, sweep_views)
// and sweeps the planes. Throws InputError when no camera is above the slab, fewer than 10
// sparse points lie in the band, or no part of the slab is seen by enough views.
[[nodiscard]] CostVolumes PlaneSweep(const DenseInput& in, const std::vector<int>& sweep_ids,
                                     const DenseOptions& o, DenseResult& r);

// Step 1, end (plane_sweep.cc): the best height per cell of each cost volume, cleaned up by
// FilterHeights, into r.height (with r.score and r.filled_cells) and r.groove_height. Takes the
// volumes to free them as soon as they are read: they are most of the sweep's memory.
void SurfaceHeights(CostVolumes cost, const DenseOptions& o, DenseResult& r);

// Step 2 (height_map.cc): the sweep's raw heights (CV_32F, NaN = none) cleaned up: a 3x3
// median, hole filling from the neighbours, enclosed holes, the edge-preserving smoothing.
// Returns the number of cells filled.
int FilterHeights(cv::Mat& height, double cell, const DenseOptions& o);

// Step 2 (height_map.cc): r.mesh from the valid cells of r.height, and r.valid_cells.
void HeightGridMesh(DenseResult& r);

// Step 3 (view_fusion.cc): the colour (and with probability maps the damage) of every vertex of
// r.mesh that `keep` marks (all when empty; the others stay grey and 0), voted by the frames
// `color_ids` that see it; sets r.color_views. Throws FileError for an unreadable or wrongly
// sized colour or probability picture.
void FuseViews(const DenseInput& in, const std::vector<int>& color_ids, const DenseOptions& o,
               const std::vector<char>& keep, DenseResult& r);

// Shared by the vertices' and the plan's fusion (view_fusion.cc):
// The bilinear value of the CV_32F picture m at (x, y), inside it.
[[nodiscard]] float SampleGrey(const cv::Mat& m, double x, double y);
// A colour frame (BGR), which must have the size of its camera's frames (FileError otherwise).
[[nodiscard]] cv::Mat ReadColorFrame(const std::filesystem::path& path,
                                     const CameraIntrinsics& intrinsics);
// An 8- or 16-bit grey probability map of a frame of `size`, as CV_32F in [0, 1].
[[nodiscard]] cv::Mat ReadProbabilityMap(const std::filesystem::path& path, const cv::Size& size);
// One point's vote over the views that see it (the vertices' and the plan's): the per-channel
// weighted median colour and the weighted mean probability of its samples.
class ViewVote {
 public:
  void Clear() {
    for (auto& c : channel_) c.clear();
    weight_sum_ = prob_sum_ = 0;
  }
  // A view's sample with weight > 0; `probability` x 65535 (0 without probability maps).
  void Add(Rgb8 color, double weight, std::uint16_t probability) {
    channel_[0].emplace_back(color.r, weight);
    channel_[1].emplace_back(color.g, weight);
    channel_[2].emplace_back(color.b, weight);
    weight_sum_ += weight;
    prob_sum_ += weight * probability / 65535.0;
  }
  [[nodiscard]] bool Empty() const { return channel_[0].empty() || !(weight_sum_ > 0); }
  // Not when Empty(). Color() sorts the samples.
  [[nodiscard]] Rgb8 Color() {
    return Rgb8{WeightedMedian(channel_[0]), WeightedMedian(channel_[1]),
                WeightedMedian(channel_[2])};
  }
  [[nodiscard]] float Probability() const { return static_cast<float>(prob_sum_ / weight_sum_); }

 private:
  std::vector<std::pair<std::uint8_t, double>> channel_[3];
  double weight_sum_ = 0, prob_sum_ = 0;
};

// The nearest integer, halves away from zero: std::lround without its library call, which was a
// fifth of the colours' time (a vertex and a view take several).
inline int RoundToInt(double v) { return static_cast<int>(v < 0 ? v - 0.5 : v + 0.5); }

}  // namespace jointdq::reconstruct::detail
