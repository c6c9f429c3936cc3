// A plan view of the slab: a grid over the slab plane (x along the joint, y across it, in the
// mesh's millimetres) holding, per cell, the colour-masked colour and damage probability that
// the views see there, looking through the slab plane (reconstruct/plan_fusion.h). The damage's
// outline lies on the slab surface, where a spall's rim breaks it: every view sees that outline
// at the same place on the plane whatever the surface reconstructed below it.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "io/colored_mesh.h"

namespace jointdq {

struct PlanMap {
  double x0_mm = 0, y0_mm = 0;  // the centre of cell (0, 0)
  double cell_mm = 0;
  int width = 0, height = 0;       // cells along x and along y
  std::vector<Rgb8> colors;        // row-major (row = y), RGB
  std::vector<float> damage;       // empty, or one per cell in [0, 1]
  std::vector<std::uint8_t> seen;  // 1 where at least one view saw the cell

  [[nodiscard]] bool empty() const { return width <= 0 || height <= 0; }
  // The cell holding (x, y), or -1 outside the grid or where no view saw it.
  [[nodiscard]] long CellAt(double x_mm, double y_mm) const {
    if (empty()) return -1;
    const double gx = std::floor((x_mm - x0_mm) / cell_mm + 0.5);
    const double gy = std::floor((y_mm - y0_mm) / cell_mm + 0.5);
    if (!(gx >= 0 && gy >= 0 && gx < width && gy < height)) return -1;
    const long c = static_cast<long>(gy) * width + static_cast<long>(gx);
    return seen[static_cast<size_t>(c)] ? c : -1;
  }
};

}  // namespace jointdq
