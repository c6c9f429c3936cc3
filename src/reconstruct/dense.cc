#include "reconstruct/dense.h"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "core/allocator.h"
#include "core/error.h"
#include "io/image_files.h"
#include "reconstruct/dense_internal.h"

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

// The frames with a pose; throws InputError when the input cannot make a surface.
std::vector<int> RegisteredFrames(const DenseInput& in) {
  const size_t n = in.frames.size();
  if (in.cam_from_world.size() != n) throw InputError("dense: one pose per frame needed");
  if (!in.colors.empty() && in.colors.size() != n) throw InputError("dense: colours per frame");
  if (!in.probability.empty() && in.probability.size() != n) {
    throw InputError("dense: probability maps per frame");
  }
  if (!in.orientation.empty() && in.orientation.size() != n) {
    throw InputError("dense: orientation records per frame");
  }
  if (in.cameras.NumFrames() != static_cast<int>(n) || !in.cameras.Valid()) {
    throw InputError("dense: a valid camera for every frame");
  }
  std::vector<int> registered;
  for (size_t f = 0; f < n; ++f) {
    if (in.cam_from_world[f]) registered.push_back(static_cast<int>(f));
  }
  if (registered.size() < 2) throw InputError("dense surface: fewer than 2 registered frames");
  if (in.sparse_points.size() < 10) throw InputError("dense surface: fewer than 10 sparse points");
  return registered;
}

// `count` of `items` spread evenly from the first to the last (all of them when count <= 0 or
// there are no more than that).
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

}  // namespace

DenseResult BuildDenseGeometry(const DenseInput& in, const DenseOptions& o) {
  o.Check();
  const std::vector<int> registered = RegisteredFrames(in);
  DenseResult r;

  // Step 1: the plane sweep over the grid and heights it lays out (plane_sweep.cc).
  auto t0 = Clock::now();
  detail::CostVolumes cost = detail::PlaneSweep(in, EvenlySpread(registered, o.sweep_views), o, r);
  r.seconds["sweep"] = Since(t0);

  // Best height per cell, parabola refinement, validity (plane_sweep.cc); median, hole filling,
  // smoothing and the mesh (step 2, height_map.cc).
  t0 = Clock::now();
  detail::SurfaceHeights(std::move(cost), o, r);
  ReturnFreedMemory();  // the cost volumes: the colours' peak is then the stage's own
  detail::HeightGridMesh(r);
  r.seconds["surface"] = Since(t0);
  if (r.mesh.triangles.empty()) {
    r.warning =
        "dense surface: no part of the slab was matched in enough views (frames without "
        "texture or overlap?); no mesh.ply written. Film the joint again in one straight, slow "
        "pass along it, 300-500 mm above the slab, so that each part of it is in several frames";
    r.mesh = ColoredMesh{};
  }
  return r;
}

void ColorDenseSurface(const DenseInput& in, const DenseOptions& o, const std::vector<char>& keep,
                       DenseResult& r) {
  o.Check();
  if (r.mesh.positions.empty()) return;
  // Step 3: colours and damage from the frames where each vertex is visible (view_fusion.cc).
  const auto t0 = Clock::now();
  detail::FuseViews(in, EvenlySpread(RegisteredFrames(in), o.color_views), o, keep, r);
  r.seconds["colors"] = Since(t0);
}

DenseResult BuildDenseSurface(const DenseInput& in, const DenseOptions& o) {
  DenseResult r = BuildDenseGeometry(in, o);
  ColorDenseSurface(in, o, {}, r);
  return r;
}

}  // namespace jointdq::reconstruct
