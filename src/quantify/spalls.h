// Per-spall measurements of the damaged regions of a mesh in the slab frame (docs/report.md):
// x along the joint, y across it with y = 0 on the sawcut line, z up with the slab surface at
// z = 0, millimetres. Inspection standards grade spalls by width, length, depth and pieces, not
// by area, so each region gets those measures and a severity class next to its area.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "io/colored_mesh.h"
#include "quantify/damage_regions.h"

namespace jointdq::quantify {

enum class SpallSeverity { kLow, kMedium, kHigh };

[[nodiscard]] std::string_view SpallSeverityName(SpallSeverity s);

// Severity classes. Defaults (field-facts.md): ASTM D5340 calls a joint 'lightly frayed' when
// its spalls are at most 25 mm wide and 13 mm deep; ASTM D6433 grades joint spalling by width
// (<= or > 102 mm) and length (<= or > 0.6 m). The number of pieces, which both standards also
// use, is not observable in a mesh. A spall is
//   low    when width <= low_max_width_mm and depth <= low_max_depth_mm,
//   medium when not low and width <= medium_max_width_mm and length <= medium_max_length_mm,
//   high   otherwise.
struct SeverityOptions {
  double low_max_width_mm = 25.0;
  double low_max_depth_mm = 13.0;
  double medium_max_width_mm = 102.0;
  double medium_max_length_mm = 600.0;
  double min_area_mm2 = 10.0;  // smaller damaged regions are counted as specks, not spalls

  // Throws InputError naming the offending option.
  void Check() const;
};

[[nodiscard]] SpallSeverity ClassifySpall(double length_mm, double width_mm, double max_depth_mm,
                                          const SeverityOptions& options);

struct Spall {
  int id = 0;            // 1 = largest area
  std::string side;      // "+y", "-y" or "both": which side of the joint line
  double x_from_mm = 0;  // extent along the joint
  double x_to_mm = 0;
  double length_mm = 0;     // x_to_mm - x_from_mm
  double width_mm = 0;      // across the joint, from the joint edge (the region's nearest
                            // point to the joint line) to its farthest point, widest side
  double max_depth_mm = 0;  // deepest point below the slab surface z = 0 (>= 0), groove aside
  double area_mm2 = 0;      // 3D surface area (what the JDI sums)
  double volume_mm3 = 0;    // material missing below z = 0 over the region's footprint
  SpallSeverity severity = SpallSeverity::kLow;
  size_t num_faces = 0;
};

struct SpallSummary {
  std::vector<Spall> spalls;  // regions of at least options.min_area_mm2, largest first
  int specks = 0;             // smaller regions
  double specks_area_mm2 = 0;
};

// `mesh_mm` in the slab frame; `regions` from FindDamageRegions (with their faces). With a
// `groove_width_mm` (the sawcut groove's measured opening, 0: none) a spall's depth is measured
// on its own surface: vertices within half of it from the joint line and more than
// `groove_min_depth_mm` below the slab, or more than `groove_rim_mm` inside its edge, lie in the
// groove (a damaged face at the rim reaches down its wall), so they do not count towards
// max_depth_mm unless the region has no others.
[[nodiscard]] SpallSummary MeasureSpalls(const ColoredMesh& mesh_mm,
                                         const std::vector<DamageRegion>& regions,
                                         const SeverityOptions& options, double groove_width_mm = 0,
                                         double groove_min_depth_mm = 2.0,
                                         double groove_rim_mm = 1.0);

}  // namespace jointdq::quantify
