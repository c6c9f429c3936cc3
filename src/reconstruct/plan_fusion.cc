#include "reconstruct/plan_fusion.h"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "core/error.h"
#include "core/parallel.h"
#include "reconstruct/dense_internal.h"
#include "reconstruct/reconstruct.h"
#include "reconstruct/view_fusion.h"

namespace jointdq::reconstruct {

void PlanFusionOptions::Check() const {
  if (!std::isfinite(cell_mm) || !(cell_mm > 0)) {
    throw InputError("the plan's cell must be a positive number of mm");
  }
  if (!std::isfinite(groove_half_width_mm) || groove_half_width_mm < 0) {
    throw InputError("the plan's groove half width must be 0 or more mm");
  }
  if (std::isnan(x_from_mm) || std::isnan(x_to_mm) || !(x_from_mm < x_to_mm)) {
    throw InputError("the plan's stretch along the joint must start before it ends");
  }
  if (threads < 1) throw InputError("the plan's fusion needs at least one thread");
}

namespace {

// A plan of more cells is refused: 500 mm of joint and 200 mm across it at 0.1 mm is 10 M.
constexpr double kMaxPlanCells = 20e6;
// Past this many samples (cells x views, 6 bytes each: about 1.2 GB) the cell is made coarser
// instead: a window of 500 x 120 mm at 0.4 mm seen by 50 frames is 19 M.
constexpr double kMaxSamples = 200e6;

// The slab's height on each side of y = 0 ([0]: y < 0, [1]: y > 0): the median height of the
// vertices beyond the groove. A side without any takes the other's; a mesh without either, 0.
std::array<double, 2> SlabHeights(const ColoredMesh& mesh, double groove_half_mm) {
  std::vector<double> z[2];
  for (const Eigen::Vector3d& p : mesh.positions) {
    if (std::abs(p.y()) > groove_half_mm + 2.0) z[p.y() > 0 ? 1 : 0].push_back(p.z());
  }
  std::array<double, 2> out{0, 0};
  bool found[2] = {false, false};
  for (int s = 0; s < 2; ++s) {
    if (z[s].empty()) continue;
    auto mid = z[s].begin() + static_cast<long>(z[s].size() / 2);
    std::nth_element(z[s].begin(), mid, z[s].end());
    out[s] = *mid;
    found[s] = true;
  }
  if (!found[0]) out[0] = out[1];
  if (!found[1]) out[1] = out[0];
  return out;
}

// The cells a view can see: the bounding box of where the rays of its picture's border meet
// the lowest and highest slab height, two cells wider; every cell when a border ray does not
// point down to the slab.
struct CellBox {
  int x0, y0, x1, y1;  // inclusive
};

CellBox Footprint(const PlanMap& plan, const PlanView& view, const std::array<double, 2>& slab_z) {
  const CellBox all{0, 0, plan.width - 1, plan.height - 1};
  const CameraIntrinsics& k = *view.camera;
  const Eigen::Vector3d center = CameraCenter(view.cam_from_world);
  const Eigen::Matrix3d world_from_cam = view.cam_from_world.linear().transpose();
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  constexpr int kSteps = 16;  // points along each side of the picture
  for (int i = 0; i <= kSteps; ++i) {
    const double a = static_cast<double>(i) / kSteps;
    const double u = a * (k.width - 1), v = a * (k.height - 1);
    for (const Eigen::Vector2d& uv : {Eigen::Vector2d(u, 0), Eigen::Vector2d(u, k.height - 1),
                                      Eigen::Vector2d(0, v), Eigen::Vector2d(k.width - 1, v)}) {
      const Eigen::Vector2d n = k.Unproject(uv);
      const Eigen::Vector3d ray = world_from_cam * Eigen::Vector3d(n.x(), n.y(), 1);
      for (double z : slab_z) {
        if (!(ray.z() < 0) || !(center.z() > z)) return all;
        const Eigen::Vector3d p = center + ray * ((z - center.z()) / ray.z());
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return all;
        x_lo = std::min(x_lo, p.x());
        x_hi = std::max(x_hi, p.x());
        y_lo = std::min(y_lo, p.y());
        y_hi = std::max(y_hi, p.y());
      }
    }
  }
  auto cell = [&](double v, double origin) { return std::floor((v - origin) / plan.cell_mm); };
  const double gx0 = cell(x_lo, plan.x0_mm) - 2, gx1 = cell(x_hi, plan.x0_mm) + 3;
  const double gy0 = cell(y_lo, plan.y0_mm) - 2, gy1 = cell(y_hi, plan.y0_mm) + 3;
  CellBox box;
  box.x0 = static_cast<int>(std::clamp(gx0, 0.0, static_cast<double>(plan.width)));
  box.x1 = static_cast<int>(std::clamp(gx1, -1.0, static_cast<double>(plan.width - 1)));
  box.y0 = static_cast<int>(std::clamp(gy0, 0.0, static_cast<double>(plan.height)));
  box.y1 = static_cast<int>(std::clamp(gy1, -1.0, static_cast<double>(plan.height - 1)));
  return box;
}

}  // namespace

PlanMap FusePlanMap(const std::vector<PlanView>& views, const ColoredMesh& mesh_mm,
                    const PlanFusionOptions& o) {
  o.Check();
  if (views.empty()) throw InputError("the plan of the damage needs at least one view");
  for (const PlanView& v : views) {
    if (!v.camera) throw std::invalid_argument("FusePlanMap: a view without its camera");
  }
  if (mesh_mm.positions.empty()) throw InputError("the plan of the damage needs a surface mesh");
  const bool with_probability = std::all_of(
      views.begin(), views.end(), [](const PlanView& v) { return !v.probability.empty(); });
  Eigen::Vector2d lo = mesh_mm.positions[0].head<2>(), hi = lo;
  for (const Eigen::Vector3d& p : mesh_mm.positions) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  lo.x() = std::max(lo.x(), o.x_from_mm);
  hi.x() = std::min(hi.x(), o.x_to_mm);
  if (!(lo.x() <= hi.x())) {
    throw InputError(
        fmt::format("the plan's stretch {:.0f} to {:.0f} mm along the joint misses "
                    "the mesh",
                    o.x_from_mm, o.x_to_mm));
  }
  PlanMap plan;
  plan.cell_mm = o.cell_mm;
  plan.x0_mm = lo.x();
  plan.y0_mm = lo.y();
  const double w0 = std::floor((hi.x() - lo.x()) / o.cell_mm) + 1;
  const double h0 = std::floor((hi.y() - lo.y()) / o.cell_mm) + 1;
  if (!(w0 * h0 <= kMaxPlanCells)) {
    throw InputError(fmt::format(
        "the plan of the damage would need {:.0f} x {:.0f} cells of {} mm: the mesh spans "
        "{:.0f} x {:.0f} mm",
        w0, h0, o.cell_mm, hi.x() - lo.x(), hi.y() - lo.y()));
  }
  const double samples = w0 * h0 * static_cast<double>(views.size());
  if (samples > kMaxSamples) plan.cell_mm *= std::sqrt(samples / kMaxSamples);
  const double w = std::floor((hi.x() - lo.x()) / plan.cell_mm) + 1;
  const double h = std::floor((hi.y() - lo.y()) / plan.cell_mm) + 1;
  plan.width = static_cast<int>(w);
  plan.height = static_cast<int>(h);
  const size_t cells = static_cast<size_t>(plan.width) * static_cast<size_t>(plan.height);
  const size_t nv = views.size();
  const std::array<double, 2> slab_z = SlabHeights(mesh_mm, o.groove_half_width_mm);
  auto point = [&](size_t c) {
    const double x =
        plan.x0_mm + static_cast<double>(c % static_cast<size_t>(plan.width)) * plan.cell_mm;
    const double y =
        plan.y0_mm + static_cast<double>(c / static_cast<size_t>(plan.width)) * plan.cell_mm;
    return Eigen::Vector3d(x, y, slab_z[y > 0 ? 1 : 0]);
  };

  // What each view sees of each cell, at cell * views + view: 6 bytes a sample.
  std::vector<Rgb8> color(cells * nv);
  std::vector<std::uint16_t> probability(with_probability ? cells * nv : 0);
  std::vector<std::uint8_t> seen(cells * nv, 0);
  std::vector<Eigen::Vector3d> centers(nv);
  ParallelFor(static_cast<int>(nv), o.threads, [&](int vi) {
    const PlanView& view = views[static_cast<size_t>(vi)];
    const CameraIntrinsics& k = *view.camera;
    const cv::Mat bgr = detail::ReadColorFrame(view.colors, k);
    const cv::Mat prob =
        with_probability ? detail::ReadProbabilityMap(view.probability, bgr.size()) : cv::Mat();
    centers[static_cast<size_t>(vi)] = CameraCenter(view.cam_from_world);
    const CellBox box = Footprint(plan, view, slab_z);
    for (int gy = box.y0; gy <= box.y1; ++gy) {
      for (int gx = box.x0; gx <= box.x1; ++gx) {
        const size_t c =
            static_cast<size_t>(gy) * static_cast<size_t>(plan.width) + static_cast<size_t>(gx);
        const Eigen::Vector3d pc = view.cam_from_world * point(c);
        if (pc.z() <= 0) continue;
        const Eigen::Vector2d uv = k.Project(pc);
        if (!(uv.x() >= 0 && uv.y() >= 0 && uv.x() <= bgr.cols - 1 && uv.y() <= bgr.rows - 1)) {
          continue;
        }
        const size_t s = c * nv + static_cast<size_t>(vi);
        // Nearest pixel: the masks' red is categorical (as for the vertices).
        const cv::Vec3b px =
            bgr.at<cv::Vec3b>(detail::RoundToInt(uv.y()), detail::RoundToInt(uv.x()));
        color[s] = Rgb8{px[2], px[1], px[0]};
        if (with_probability) {
          probability[s] = static_cast<std::uint16_t>(detail::RoundToInt(
              std::clamp(detail::SampleGrey(prob, uv.x(), uv.y()), 0.f, 1.f) * 65535.f));
        }
        seen[s] = 1;
      }
    }
  });

  plan.colors.assign(cells, Rgb8{128, 128, 128});
  plan.seen.assign(cells, 0);
  if (with_probability) plan.damage.assign(cells, 0.f);
  constexpr size_t kBlock = 8192;
  const int blocks = static_cast<int>((cells + kBlock - 1) / kBlock);
  ParallelFor(blocks, o.threads, [&](int b) {
    detail::ViewVote vote;
    const size_t end = std::min(cells, (static_cast<size_t>(b) + 1) * kBlock);
    for (size_t c = static_cast<size_t>(b) * kBlock; c < end; ++c) {
      vote.Clear();
      const Eigen::Vector3d p = point(c);
      for (size_t vi = 0; vi < nv; ++vi) {
        const size_t s = c * nv + vi;
        if (!seen[s]) continue;
        const double wt = o.weight_by_resolution ? ViewResolutionWeight(centers[vi], p) : 1.0;
        if (!(wt > 0)) continue;
        vote.Add(color[s], wt, with_probability ? probability[s] : 0);
      }
      if (vote.Empty()) continue;
      plan.colors[c] = vote.Color();
      if (with_probability) plan.damage[c] = vote.Probability();
      plan.seen[c] = 1;
    }
  });
  return plan;
}

PlanMap FuseReconstructionPlan(const ReconstructResult& recon,
                               const std::filesystem::path& colors_dir,
                               const std::filesystem::path& probability_dir,
                               const ColoredMesh& mesh_mm, int threads, double x_from_mm,
                               double x_to_mm, double cell_mm) {
  const std::vector<std::filesystem::path> colors =
      MatchByStem(recon.frames, colors_dir, "colour-masked");
  std::error_code ec;
  std::vector<std::filesystem::path> probability;
  if (!probability_dir.empty() && std::filesystem::is_directory(probability_dir, ec)) {
    probability = MatchByStem(recon.frames, probability_dir, "probability");
  }
  std::vector<PlanView> views;
  for (size_t f = 0; f < recon.frames.size(); ++f) {
    if (f >= recon.cam_from_world.size() || !recon.cam_from_world[f]) continue;
    PlanView v;
    v.camera = &recon.cameras.ForFrame(static_cast<int>(f));
    v.cam_from_world = *recon.cam_from_world[f];
    v.colors = colors[f];
    if (!probability.empty()) v.probability = probability[f];
    views.push_back(std::move(v));
  }
  PlanFusionOptions o;
  if (cell_mm > 0) {
    o.cell_mm = cell_mm;
  } else if (recon.dense && recon.dense->cell > 0) {
    o.cell_mm = recon.dense->cell;
  }
  o.groove_half_width_mm = 0.5 * recon.groove_width_mm;
  o.threads = threads;
  o.x_from_mm = x_from_mm;
  o.x_to_mm = x_to_mm;
  return FusePlanMap(views, mesh_mm, o);
}

}  // namespace jointdq::reconstruct
