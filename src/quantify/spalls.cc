#include "quantify/spalls.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "quantify/quantify.h"

namespace jointdq::quantify {
namespace {

void CheckPositive(double v, const char* option) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw InputError(std::string(option) + " must be a positive number (got " + std::to_string(v) +
                     ")");
  }
}

// A spall's deepest point: the 99th percentile of its face corners' depths. The single deepest
// vertex of a reconstructed spall is often an outlier of the dense surface (on a synthetic
// joint: 33 mm where the spall is 16 mm deep, 56 of about 48,000 vertices), which would also set
// its severity class.
double RobustDeepest(std::vector<double> depths) {
  if (depths.empty()) return 0;
  const size_t k = static_cast<size_t>(0.99 * static_cast<double>(depths.size() - 1));
  std::nth_element(depths.begin(), depths.begin() + static_cast<std::ptrdiff_t>(k), depths.end());
  return depths[k];
}

}  // namespace

std::string_view SpallSeverityName(SpallSeverity s) {
  switch (s) {
    case SpallSeverity::kLow:
      return "low";
    case SpallSeverity::kMedium:
      return "medium";
    case SpallSeverity::kHigh:
      break;
  }
  return "high";
}

void SeverityOptions::Check() const {
  CheckPositive(low_max_width_mm, "--low-max-width-mm");
  CheckPositive(low_max_depth_mm, "--low-max-depth-mm");
  CheckPositive(medium_max_width_mm, "--medium-max-width-mm");
  CheckPositive(medium_max_length_mm, "--medium-max-length-mm");
  if (!std::isfinite(min_area_mm2) || min_area_mm2 < 0) {
    throw InputError("--min-spall-area-mm2 must be zero or positive (got " +
                     std::to_string(min_area_mm2) + ")");
  }
  if (medium_max_width_mm < low_max_width_mm) {
    throw InputError("--medium-max-width-mm (" + std::to_string(medium_max_width_mm) +
                     ") must not be below --low-max-width-mm (" + std::to_string(low_max_width_mm) +
                     ")");
  }
}

SpallSeverity ClassifySpall(double length_mm, double width_mm, double max_depth_mm,
                            const SeverityOptions& o) {
  if (width_mm <= o.low_max_width_mm && max_depth_mm <= o.low_max_depth_mm) {
    return SpallSeverity::kLow;
  }
  if (width_mm <= o.medium_max_width_mm && length_mm <= o.medium_max_length_mm) {
    return SpallSeverity::kMedium;
  }
  return SpallSeverity::kHigh;
}

SpallSummary MeasureSpalls(const ColoredMesh& mesh, const std::vector<DamageRegion>& regions,
                           const SeverityOptions& options, double groove_width_mm,
                           double groove_min_depth_mm, double groove_rim_mm) {
  options.Check();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  SpallSummary out;
  for (const DamageRegion& region : regions) {
    if (region.area_mm2 < options.min_area_mm2) {
      ++out.specks;
      out.specks_area_mm2 += region.area_mm2;
      continue;
    }
    Spall s;
    s.area_mm2 = region.area_mm2;
    s.num_faces = region.faces.size();
    double x_min = kInf, x_max = -kInf;
    // Depths below the slab of the region's vertex corners, beside the groove and in it.
    std::vector<double> depths, groove_depths;
    // Nearest and farthest distance from the joint line on each side (+y, -y).
    double near[2] = {kInf, kInf}, far[2] = {-kInf, -kInf};
    for (std::uint32_t f : region.faces) {
      const Triangle& t = mesh.triangles[f];
      const Eigen::Vector3d& a = mesh.positions[t[0]];
      const Eigen::Vector3d& b = mesh.positions[t[1]];
      const Eigen::Vector3d& c = mesh.positions[t[2]];
      for (const Eigen::Vector3d* p : {&a, &b, &c}) {
        x_min = std::min(x_min, p->x());
        x_max = std::max(x_max, p->x());
        const bool in_groove =
            InSawcutGroove(p->y(), p->z(), groove_width_mm, groove_min_depth_mm, groove_rim_mm);
        (in_groove ? groove_depths : depths).push_back(-p->z());
        const int side = p->y() >= 0 ? 0 : 1;
        near[side] = std::min(near[side], std::abs(p->y()));
        far[side] = std::max(far[side], std::abs(p->y()));
      }
      // Volume below the slab plane over the face's footprint (projected area x mean depth).
      const double footprint =
          0.5 * std::abs((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y()));
      const double mean_depth = -(a.z() + b.z() + c.z()) / 3.0;
      if (mean_depth > 0) s.volume_mm3 += footprint * mean_depth;
    }
    const bool pos = far[0] >= 0, neg = far[1] >= 0;
    s.side = pos && neg ? "both" : (pos ? "+y" : "-y");
    for (int side = 0; side < 2; ++side) {
      if (far[side] >= 0) s.width_mm = std::max(s.width_mm, far[side] - near[side]);
    }
    s.x_from_mm = x_min;
    s.x_to_mm = x_max;
    s.length_mm = x_max - x_min;
    s.max_depth_mm = std::max(0.0, RobustDeepest(depths.empty() ? groove_depths : depths));
    s.severity = ClassifySpall(s.length_mm, s.width_mm, s.max_depth_mm, options);
    out.spalls.push_back(s);
  }
  std::stable_sort(out.spalls.begin(), out.spalls.end(),
                   [](const Spall& a, const Spall& b) { return a.area_mm2 > b.area_mm2; });
  for (size_t i = 0; i < out.spalls.size(); ++i) out.spalls[i].id = static_cast<int>(i) + 1;
  return out;
}

}  // namespace jointdq::quantify
