// Step 4 of the dense surface (dense.h): the sawcut groove in its height map, which the
// reconstruction turns x onto and puts y = 0 on.
#pragma once

#include "reconstruct/dense.h"

namespace jointdq::reconstruct {

// The sawcut groove in the height map (`groove_height` when there is one). In every grid column
// each run of cells lower than depth / 2 below the slab (or missing) between two cells back at slab
// level is a candidate when it is at most `max_width` wide (wider: a spall joins the groove there)
// and either reaches `depth` below the slab or is mostly missing cells, at least depth / 2 wide (a
// deep, narrow groove hides its floor and a wall from most views, often all of it); its point is
// half-way between the rims. A RANSAC line (tolerance 4 cells, one vote per column) through those
// points, refitted by least squares; found when at least 30% of the columns with a candidate
// (and at least 20) agree.
// The groove's cross-section over the agreeing columns then gives its width and centre: the
// offsets across the line where more than half the columns are missing or more than depth / 2
// off the slab (false heights inside a deep groove, at slab level or above it, split it into
// several candidates); the line is moved onto that centre.
struct JointLine {
  bool found = false;
  double slope = 0, offset = 0;  // y = slope * x + offset, world units
  double width = 0;              // the groove's opening at depth / 2 off the slab, world units
  int support = 0, candidates = 0;
};
[[nodiscard]] JointLine DetectJointLine(const DenseResult& dense, double depth, double max_width);

}  // namespace jointdq::reconstruct
