#include "quantify/quantify.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/error.h"
#include "quantify/disjoint_sets.h"

namespace jointdq::quantify {
namespace {

void CheckThreshold(int t, const std::string& option) {
  if (t < 0 || t > 255) {
    throw InputError(option + " must be between 0 and 255 (got " + std::to_string(t) + ")");
  }
}

void CheckPositive(double v, const std::string& option) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw InputError(option + " must be a positive number (got " + std::to_string(v) + ")");
  }
}

// Inside or on the border of a convex quadrilateral with corners in either winding order.
bool InsideQuad(const std::array<Eigen::Vector2d, 4>& q, const Eigen::Vector2d& p) {
  int positive = 0, negative = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d e = q[(i + 1) % 4] - q[i], d = p - q[i];
    const double cross = e.x() * d.y() - e.y() * d.x();
    positive += cross > 0;
    negative += cross < 0;
  }
  return positive == 0 || negative == 0;
}

}  // namespace

std::array<Eigen::Vector2d, 4> ScaleQuad(const std::array<Eigen::Vector2d, 4>& quad, double scale) {
  const Eigen::Vector2d c = (quad[0] + quad[1] + quad[2] + quad[3]) / 4;
  std::array<Eigen::Vector2d, 4> out;
  for (int i = 0; i < 4; ++i) out[i] = c + scale * (quad[i] - c);
  return out;
}

void QuantifyOptions::Check() const {
  CheckThreshold(threshold, "--threshold");
  for (int t : sweep_thresholds) CheckThreshold(t, "--sweep");
  CheckPositive(scale_to_mm, "--scale");
  CheckPositive(length_mm, "--length-mm");
  CheckPositive(dmax_mm, "--dmax-mm");
  CheckPositive(accept_below_percent, "--accept-below");
  if (!std::isfinite(groove_width_mm) || groove_width_mm < 0 || groove_width_mm > 50) {
    throw InputError("--groove-width-mm must be 0 (no groove exclusion) to 50 mm");
  }
  if (!std::isfinite(groove_min_depth_mm) || groove_min_depth_mm < 0) {
    throw InputError("--groove-min-depth-mm must be 0 or more");
  }
  if (!std::isfinite(groove_margin_mm) || groove_margin_mm < 0 || groove_margin_mm > 10) {
    throw InputError("--groove-margin-mm must be 0 to 10 mm");
  }
  if (!std::isfinite(groove_rim_mm) || groove_rim_mm < 0) {
    throw InputError("--groove-rim-mm must be 0 or more");
  }
  if (!std::isfinite(groove_max_height_mm) || groove_max_height_mm < 0) {
    throw InputError("--groove-max-height-mm must be 0 (no such exclusion) or more");
  }
  if (!std::isfinite(groove_height_margin_mm) || groove_height_margin_mm < 0) {
    throw InputError("--groove-height-margin-mm must be 0 or more");
  }
  if (!std::isfinite(grow_depth_mm) || grow_depth_mm < 0 || grow_depth_mm > 100) {
    throw InputError("--grow-depth-mm must be 0 (no growth) to 100 mm");
  }
  if (!std::isfinite(grow_groove_margin_mm) || grow_groove_margin_mm < 0) {
    throw InputError("--grow-groove-margin-mm must be 0 or more");
  }
  if (std::isnan(window_x_from) || std::isnan(window_x_to) || !(window_x_from < window_x_to)) {
    throw InputError("--window-x-mm: the window's start must be below its end");
  }
  if (plan) {
    const size_t cells = static_cast<size_t>(std::max(plan->width, 0)) *
                         static_cast<size_t>(std::max(plan->height, 0));
    if (plan->empty() || !(plan->cell_mm > 0) || plan->colors.size() != cells ||
        plan->seen.size() != cells || (!plan->damage.empty() && plan->damage.size() != cells)) {
      throw InputError("the plan of the damage is empty or malformed");
    }
    if (rule == DamageRule::kProbability && plan->damage.empty()) {
      throw InputError("the probability rule needs a plan with damage probabilities");
    }
  }
  if (!std::isfinite(min_probability) || min_probability <= 0.0 || min_probability > 1.0) {
    throw InputError("--min-probability must be in (0, 1] (got " + std::to_string(min_probability) +
                     ")");
  }
}

QuantifyOptions DecidedOnPlan(QuantifyOptions options, const PlanMap* plan) {
  options.plan = plan;
  options.groove_rim_mm = 0;
  options.groove_margin_mm = kPlanGrooveMarginMm;
  return options;
}

double JdiPercent(double damage_area_mm2, double length_mm, double dmax_mm) {
  return 100.0 * damage_area_mm2 / (3.0 * length_mm * dmax_mm);
}

namespace {

// Per vertex, the damage score: a vertex is damage at threshold t iff t < score. With
// probabilities the scores are 0-255 probabilities (ProbabilityScore).
std::vector<std::uint8_t> VertexScores(const ColoredMesh& mesh, const QuantifyOptions& options) {
  const bool by_probability = options.rule == DamageRule::kProbability;
  std::vector<std::uint8_t> vertex_score(mesh.positions.size());
  for (size_t v = 0; v < vertex_score.size(); ++v) {
    vertex_score[v] =
        static_cast<std::uint8_t>(by_probability ? ProbabilityScore(mesh.damage[v])
                                                 : DamageScore(mesh.colors[v], options.rule));
  }
  return vertex_score;
}

// Per face, its area and score (0 where excluded), and the area and face count at each score,
// from which every threshold's damaged area follows.
struct FaceScores {
  std::vector<double> area_mm2;
  std::vector<std::uint8_t> score;
  std::vector<std::uint8_t> excluded;  // outside the window, in a marker or in the groove
  std::array<double, 256> area_by_score{};
  std::array<size_t, 256> faces_by_score{};
};

// The score of the plan's cell under a face's centre (mm): its colour's, or with the
// probability rule its damage's; 0 where no view saw it.
std::uint8_t PlanScore(const PlanMap& plan, const Eigen::Vector3d& centre_mm,
                       const QuantifyOptions& options) {
  const long c = plan.CellAt(centre_mm.x(), centre_mm.y());
  if (c < 0) return 0;
  const size_t k = static_cast<size_t>(c);
  return static_cast<std::uint8_t>(options.rule == DamageRule::kProbability
                                       ? ProbabilityScore(plan.damage[k])
                                       : DamageScore(plan.colors[k], options.rule));
}

// A face's score is its vertices' lowest (or with a plan, its centre's cell's), or 0 where it is
// excluded: outside the window (not surface either), inside a marker's quad, or in the sawcut
// groove. Fills the surface and exclusion counts of `result` and its face_is_damage at `threshold`.
FaceScores ScoreFaces(const ColoredMesh& mesh, const QuantifyOptions& options, int threshold,
                      const std::vector<std::uint8_t>& vertex_score, QuantifyResult& result) {
  const size_t num_faces = mesh.triangles.size();
  const double area_scale = options.scale_to_mm * options.scale_to_mm;
  const bool groove = options.groove_width_mm > 0;
  FaceScores faces;
  faces.area_mm2.resize(num_faces);
  faces.score.resize(num_faces);
  faces.excluded.assign(num_faces, 0);
  for (size_t f = 0; f < num_faces; ++f) {
    const Triangle& t = mesh.triangles[f];
    const double area = TriangleArea(mesh, t) * area_scale;
    faces.area_mm2[f] = area;
    const Eigen::Vector3d c =
        (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0;
    if (!(c.x() >= options.window_x_from && c.x() <= options.window_x_to)) {
      ++result.faces_outside_window;
      result.outside_window_area_mm2 += area;
      faces.excluded[f] = 1;  // its score stays 0: never damage, not in the sweep
      continue;
    }
    result.surface_area_mm2 += area;
    std::uint8_t score =
        options.plan ? PlanScore(*options.plan, c * options.scale_to_mm, options)
                     : std::min({vertex_score[t[0]], vertex_score[t[1]], vertex_score[t[2]]});
    if (!options.excluded_quads.empty() || groove) {
      bool in_marker = false;
      for (const auto& q : options.excluded_quads) {
        if (InsideQuad(q, c.head<2>())) {
          score = 0;
          in_marker = true;
          ++result.faces_excluded;
          faces.excluded[f] = 1;
          result.excluded_area_mm2 += area;
          break;
        }
      }
      const double y_mm = c.y() * options.scale_to_mm, z_mm = c.z() * options.scale_to_mm;
      if (groove && !in_marker &&
          (InSawcutGroove(y_mm, z_mm, options.groove_width_mm + 2 * options.groove_margin_mm,
                          options.groove_min_depth_mm, options.groove_rim_mm) ||
           AboveSlabAtGroove(y_mm, z_mm, options.groove_width_mm, options.groove_max_height_mm,
                             options.groove_height_margin_mm))) {
        ++result.faces_in_groove;
        result.groove_area_mm2 += area;
        if (threshold < score) result.groove_damage_area_mm2 += area;
        score = 0;
        faces.excluded[f] = 1;
      }
    }
    faces.area_by_score[score] += area;
    ++faces.faces_by_score[score];
    faces.score[f] = score;
    if (threshold < score) result.face_is_damage[f] = 1;
  }
  return faces;
}

// The slab's height on each side of the joint (mm; [0]: y < 0, [1]: y > 0): the median height
// of the vertices in the window beyond `band` from the joint line.
void MeasureSlabHeights(const ColoredMesh& mesh, const QuantifyOptions& options, double band,
                        double (&slab_z_mm)[2]) {
  const double s = options.scale_to_mm;
  std::vector<double> side_z[2];
  for (const auto& p : mesh.positions) {
    if (std::abs(p.y() * s) >= band && p.x() >= options.window_x_from &&
        p.x() <= options.window_x_to) {
      side_z[p.y() > 0].push_back(p.z() * s);
    }
  }
  for (int side = 0; side < 2; ++side) {
    auto& z = side_z[side];
    if (z.empty()) continue;
    std::nth_element(z.begin(), z.begin() + static_cast<long>(z.size() / 2), z.end());
    slab_z_mm[side] = z[z.size() / 2];
  }
}

// Depression growth. A growable face (below its slab, off the groove band and the markers) is
// damage at threshold t when a face of score > t lies in, or shares a vertex with, its
// connected set of growable faces: its score becomes the highest score there, so every
// threshold of the sweep sees the growth through area_by_score.
void GrowDepressions(const ColoredMesh& mesh, const QuantifyOptions& options, int threshold,
                     FaceScores& faces, QuantifyResult& result) {
  const size_t num_faces = mesh.triangles.size();
  const double s = options.scale_to_mm;
  const double band = 0.5 * options.groove_width_mm + options.grow_groove_margin_mm;
  MeasureSlabHeights(mesh, options, band, result.slab_z_mm);
  std::vector<std::uint8_t> growable(num_faces, 0);
  DisjointSets sets(mesh.positions.size());
  for (size_t f = 0; f < num_faces; ++f) {
    if (faces.excluded[f]) continue;
    const Triangle& t = mesh.triangles[f];
    const double cy =
        s * (mesh.positions[t[0]].y() + mesh.positions[t[1]].y() + mesh.positions[t[2]].y()) / 3;
    if (std::abs(cy) < band) continue;
    const double below = result.slab_z_mm[cy > 0] - options.grow_depth_mm;
    growable[f] = s * mesh.positions[t[0]].z() < below && s * mesh.positions[t[1]].z() < below &&
                  s * mesh.positions[t[2]].z() < below;
    if (growable[f]) {
      sets.Union(t[0], t[1]);
      sets.Union(t[0], t[2]);
    }
  }
  // The highest score of the faces at each set's vertices (each vertex is its own set unless
  // growable faces joined it).
  std::vector<std::uint8_t> set_score(mesh.positions.size(), 0);
  for (size_t f = 0; f < num_faces; ++f) {
    for (std::uint32_t v : mesh.triangles[f]) {
      std::uint8_t& m = set_score[sets.Find(v)];
      m = std::max(m, faces.score[f]);
    }
  }
  for (size_t f = 0; f < num_faces; ++f) {
    if (!growable[f]) continue;
    const std::uint8_t own = faces.score[f];
    const std::uint8_t grown = set_score[sets.Find(mesh.triangles[f][0])];
    if (grown <= own) continue;
    faces.area_by_score[own] -= faces.area_mm2[f];
    --faces.faces_by_score[own];
    faces.area_by_score[grown] += faces.area_mm2[f];
    ++faces.faces_by_score[grown];
    if (own <= threshold && threshold < grown) {
      result.face_is_damage[f] = 1;
      result.grown_area_mm2 += faces.area_mm2[f];
      ++result.faces_grown;
    }
  }
}

// The damaged area and JDI at threshold t: every face whose score exceeds t.
SweepPoint AtThreshold(const FaceScores& faces, int threshold, const QuantifyOptions& options) {
  SweepPoint p;
  p.threshold = threshold;
  for (int s = threshold + 1; s < 256; ++s) {
    p.damage_area_mm2 += faces.area_by_score[s];
    p.faces_damaged += faces.faces_by_score[s];
  }
  p.jdi_percent = JdiPercent(p.damage_area_mm2, options.length_mm, options.dmax_mm);
  return p;
}

// QuantifyResult::window_covered_mm: the 1 mm steps of a finite window along x in which some
// face's centroid lies within kCoverageHalfWidthMm of y = 0.
double WindowCoveredMm(const ColoredMesh& mesh, const QuantifyOptions& options) {
  if (!std::isfinite(options.window_x_from) || !std::isfinite(options.window_x_to)) return 0;
  const double s = options.scale_to_mm;
  const double from_mm = options.window_x_from * s, length_mm = options.window_x_to * s - from_mm;
  const size_t steps = static_cast<size_t>(std::ceil(length_mm));
  if (steps == 0) return 0;
  std::vector<std::uint8_t> seen(steps, 0);
  for (const Triangle& t : mesh.triangles) {
    const Eigen::Vector3d c =
        (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) * (s / 3.0);
    if (!(std::abs(c.y()) <= kCoverageHalfWidthMm)) continue;
    const double k = std::floor(c.x() - from_mm);
    if (k >= 0 && k < static_cast<double>(steps)) seen[static_cast<size_t>(k)] = 1;
  }
  const size_t covered = static_cast<size_t>(std::count(seen.begin(), seen.end(), 1));
  // The last step may be a fraction of a millimetre.
  const double last = length_mm - static_cast<double>(steps - 1);
  return static_cast<double>(covered) - (seen.back() ? 1.0 - last : 0.0);
}

}  // namespace

QuantifyResult Quantify(const ColoredMesh& mesh, const QuantifyOptions& options) {
  options.Check();
  // With probabilities the threshold follows from min_probability; sweep thresholds are then on
  // the 0-255 probability scale.
  const bool by_probability = options.rule == DamageRule::kProbability;
  if (by_probability && mesh.damage.size() != mesh.positions.size()) {
    throw InputError(
        "the mesh has no per-vertex damage probability (a 'damage' vertex property); "
        "quantify it by colour instead");
  }
  const int threshold =
      by_probability ? ProbabilityThreshold(options.min_probability) : options.threshold;
  QuantifyResult result;
  result.faces_total = mesh.triangles.size();
  result.face_is_damage.assign(mesh.triangles.size(), 0);
  FaceScores faces = ScoreFaces(mesh, options, threshold, VertexScores(mesh, options), result);
  if (options.grow_depth_mm > 0) GrowDepressions(mesh, options, threshold, faces, result);

  const SweepPoint main = AtThreshold(faces, threshold, options);
  result.faces_damaged = main.faces_damaged;
  result.damage_area_mm2 = main.damage_area_mm2;
  result.jdi_percent = main.jdi_percent;
  result.acceptable = result.jdi_percent < options.accept_below_percent;
  for (int t : options.sweep_thresholds) result.sweep.push_back(AtThreshold(faces, t, options));
  result.regions =
      FindDamageRegions(mesh, result.face_is_damage, faces.area_mm2, options.scale_to_mm);
  // Every damaged face lies in one region.
  for (const DamageRegion& r : result.regions) {
    result.damage_planimetric_area_mm2 += r.planimetric_area_mm2;
  }
  result.window_covered_mm = WindowCoveredMm(mesh, options);
  return result;
}

ColoredMesh PaintDamageGreen(const ColoredMesh& mesh,
                             const std::vector<std::uint8_t>& face_is_damage) {
  constexpr Rgb8 kGreen{0, 255, 0};
  ColoredMesh out = mesh;
  const size_t n = mesh.positions.size();
  std::vector<std::uint8_t> used_by_damage(n, 0), used_by_other(n, 0);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    auto& used = face_is_damage[f] ? used_by_damage : used_by_other;
    for (std::uint32_t v : mesh.triangles[f]) used[v] = 1;
  }
  // Green copy of each vertex that damaged faces use: the vertex itself, or a split-off copy
  // when undamaged faces use it too.
  std::vector<std::uint32_t> green_vertex(n, 0);
  for (size_t v = 0; v < n; ++v) {
    if (!used_by_damage[v]) continue;
    if (used_by_other[v]) {
      green_vertex[v] = static_cast<std::uint32_t>(out.positions.size());
      out.positions.push_back(mesh.positions[v]);
      out.colors.push_back(kGreen);
      if (!out.damage.empty()) out.damage.push_back(mesh.damage[v]);
    } else {
      green_vertex[v] = static_cast<std::uint32_t>(v);
      out.colors[v] = kGreen;
    }
  }
  for (size_t f = 0; f < out.triangles.size(); ++f) {
    if (!face_is_damage[f]) continue;
    for (std::uint32_t& v : out.triangles[f]) v = green_vertex[v];
  }
  return out;
}

}  // namespace jointdq::quantify
