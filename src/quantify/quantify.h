// The damage quantification algorithm (DQA) of Tran & Roesler, section 2.3: faces whose three
// vertices are damage-red are damage; their 3D areas sum to the damaged surface, normalised to the
// Joint Damage Index JDI(%) = 100 * area / (3 * L * Dmax).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "io/colored_mesh.h"
#include "io/plan_map.h"
#include "quantify/damage_regions.h"
#include "quantify/damage_rule.h"

namespace jointdq::quantify {

struct QuantifyOptions {
  int threshold = 230;                 // red threshold t, 0-255 (the paper's best: 230)
  DamageRule rule = DamageRule::kRed;  // see damage_rule.h
  double min_probability = 0.5;        // kProbability: a vertex is damage when p >= this
  double scale_to_mm = 1.0;            // multiplies mesh coordinates into mm (1000 for metres)
  double length_mm = 500.0;            // L: observed sawcut length
  double dmax_mm = 25.0;               // Dmax: maximum aggregate size
  double accept_below_percent = 3.0;   // a joint is acceptable when JDI < this (the paper: 3 %)
  std::vector<int> sweep_thresholds;   // extra thresholds to report (the paper's Table 2)
  // Convex quadrilaterals in the mesh's x-y plane (mesh units, corners in order) where nothing
  // is damage: the printed scale markers, whose black-and-white pattern is not pavement.
  std::vector<std::array<Eigen::Vector2d, 4>> excluded_quads;
  // The sawcut groove, in a mesh aligned as in docs/architecture.md (x along it, y = 0 on it, the
  // slab at z = 0): faces whose centroid lies less than groove_width_mm / 2 from y = 0 and more
  // than groove_min_depth_mm below the slab are the sawcut's walls and floor, which the colour
  // masks paint red beside a spall but which are not damage. Nearer the joint line than
  // groove_rim_mm inside that half width, a face is groove at any height: there is no slab
  // surface in the cut, and a surface there is the reconstruction bridging a groove that the
  // views did not see into (coloured by the spall beside it). 0: no such exclusion (the paper).
  double groove_width_mm = 0;
  double groove_min_depth_mm = 2.0;
  double groove_rim_mm = 1.0;
  // The groove's exclusion reaches this much further out on each side, at any height the rule
  // above allows: the measured width's own error (0.2-0.5 mm). 0: the measured width exactly.
  double groove_margin_mm = 0;
  // Nothing at a sawcut stands above the slab: a face whose centroid lies less than
  // groove_width_mm / 2 + groove_height_margin_mm from y = 0 and more than groove_max_height_mm
  // above the slab is the reconstruction bridging the cut at a false height (a ridge along the
  // groove's edge, which the colour masks paint red beside a spall), and is groove too.
  // 0: no such exclusion.
  double groove_max_height_mm = 1.0;
  double groove_height_margin_mm = 1.0;
  // Depression growth (not in the paper): the colour-masked frames often cover a spall only in
  // part, its floor being the same colour as sound concrete. With grow_depth_mm > 0, the damage
  // the rule finds grows over the faces connected to it (sharing a vertex) whose three vertices
  // lie more than grow_depth_mm below the slab on their side of the joint (the median height of
  // each side's vertices beyond the groove), so a spall the masks touch is counted whole. The
  // growth stays grow_groove_margin_mm beyond the sawcut groove's half width (the groove is a
  // depression along the whole joint) and out of the excluded quads. 0: off (the paper's rule).
  double grow_depth_mm = 0;
  double grow_groove_margin_mm = 1.0;
  // The stretch of joint measured: faces whose centroid x (mesh units, along the joint) lies
  // outside [window_x_from, window_x_to] are neither surface nor damage. The JDI divides by
  // L = length_mm of joint, while a video's frames see well past both ends of the stretch it
  // films: without a window the damage beside it would count against the same L. Default: the
  // whole mesh (the paper).
  double window_x_from = -std::numeric_limits<double>::infinity();
  double window_x_to = std::numeric_limits<double>::infinity();
  // The plan view of the damage (io/plan_map.h, in mm), or null. When given, a face's damage is
  // decided by the plan's cell under its centre (its colour by `rule` and `threshold`, or its
  // probability by min_probability) instead of by its three vertices: the damage's outline as
  // the views see it on the slab plane, kept at its size however rough the surface below it
  // and however few cells a spot spans. The caller keeps it alive.
  const PlanMap* plan = nullptr;

  // Throws InputError naming the offending option.
  void Check() const;
};

// `options` deciding its faces on `plan`. The plan paints the groove red beside a spall, its
// rays into the groove meeting the spall's wall and floor behind it; there is no slab surface
// in the groove to decide on, so with a groove width all of the groove is groove at any height
// (rim 0), and kPlanGrooveMarginMm beyond its measured edges.
inline constexpr double kPlanGrooveMarginMm = 0.25;
[[nodiscard]] QuantifyOptions DecidedOnPlan(QuantifyOptions options, const PlanMap* plan);

// Whether a point (mm, in the aligned mesh) lies in the sawcut groove as QuantifyOptions
// describes it: within half the groove's width of y = 0 and either more than `min_depth_mm`
// down or more than `rim_mm` inside the groove's edge.
[[nodiscard]] inline bool InSawcutGroove(double y_mm, double z_mm, double groove_width_mm,
                                         double min_depth_mm, double rim_mm) {
  const double half = 0.5 * groove_width_mm;
  return std::abs(y_mm) < half && (-z_mm > min_depth_mm || std::abs(y_mm) < half - rim_mm);
}

// Whether a point (mm, in the aligned mesh) stands higher than `max_height_mm` above the slab
// within `margin_mm` beyond the groove's half width (QuantifyOptions::groove_max_height_mm).
[[nodiscard]] inline bool AboveSlabAtGroove(double y_mm, double z_mm, double groove_width_mm,
                                            double max_height_mm, double margin_mm) {
  return max_height_mm > 0 && groove_width_mm > 0 &&
         std::abs(y_mm) < 0.5 * groove_width_mm + margin_mm && z_mm > max_height_mm;
}

struct SweepPoint {
  int threshold = 0;
  size_t faces_damaged = 0;
  double damage_area_mm2 = 0.0;
  double jdi_percent = 0.0;
};

struct QuantifyResult {
  size_t faces_total = 0;
  size_t faces_damaged = 0;
  double surface_area_mm2 = 0.0;  // area of the mesh inside the window
  double damage_area_mm2 = 0.0;   // the damaged faces' 3D surface area (the paper's)
  // The same faces projected on the mesh's x-y plane (the slab plane of an aligned mesh): the
  // damage as a plan view or a survey sketch shows it, without its walls and floor relief.
  double damage_planimetric_area_mm2 = 0.0;
  double jdi_percent = 0.0;
  bool acceptable = true;
  std::vector<DamageRegion> regions;         // connected damaged regions, largest first
  std::vector<SweepPoint> sweep;             // one per options.sweep_thresholds, in order
  std::vector<std::uint8_t> face_is_damage;  // one per face, 1 = damage at options.threshold
  size_t faces_excluded = 0;                 // faces inside options.excluded_quads
  double excluded_area_mm2 = 0;
  size_t faces_in_groove = 0;  // faces excluded as the sawcut groove (options.groove_width_mm)
  double groove_area_mm2 = 0;
  double groove_damage_area_mm2 = 0;  // of which damage-coloured at options.threshold
  size_t faces_outside_window = 0;    // faces outside options.window_x_from..window_x_to
  double outside_window_area_mm2 = 0;
  // How much of a finite window the mesh covers: the millimetres of window_x_from..window_x_to
  // (in 1 mm steps along the joint) where some face lies within kCoverageHalfWidthMm of the
  // joint line (y = 0). A sweep that stops short of the stretch it is said to measure leaves
  // the rest unseen while the JDI still divides by L. 0 without a finite window.
  double window_covered_mm = 0;
  // Depression growth (options.grow_depth_mm) at options.threshold: the faces and area it added
  // to the rule's, and the slab height on each side it measured depth from (mm).
  size_t faces_grown = 0;
  double grown_area_mm2 = 0;
  double slab_z_mm[2] = {0, 0};  // [0]: y < 0, [1]: y > 0
};

// The band either side of the joint line in which QuantifyResult::window_covered_mm looks for
// surface: the damage measured lies along the joint, and a sweep that sees this band sees it.
inline constexpr double kCoverageHalfWidthMm = 20.0;

// The marker's square scaled by `scale` about its centre (for QuantifyOptions::excluded_quads).
[[nodiscard]] std::array<Eigen::Vector2d, 4> ScaleQuad(const std::array<Eigen::Vector2d, 4>& quad,
                                                       double scale);

// JDI(%) = 100 * area / (3 * L * Dmax).
[[nodiscard]] double JdiPercent(double damage_area_mm2, double length_mm, double dmax_mm);

// Runs the DQA on a validated mesh (see ValidateMesh). Calls options.Check().
[[nodiscard]] QuantifyResult Quantify(const ColoredMesh& mesh, const QuantifyOptions& options);

// The mesh with damaged faces green (0, 255, 0) and everything else unchanged (the paper's
// Fig. 10). Vertices shared by damaged and undamaged faces are split so undamaged faces keep
// their colours.
[[nodiscard]] ColoredMesh PaintDamageGreen(const ColoredMesh& mesh,
                                           const std::vector<std::uint8_t>& face_is_damage);

}  // namespace jointdq::quantify
