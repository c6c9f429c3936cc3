// Step 1 of the dense surface (dense.h): the plane sweep in the slab frame.
//
// After alignment the slab is z = 0 and the cameras look down on it, so the joint's surface is a
// height field z(x, y) seen from above (the synthetic ground truth is one too). For every height
// hypothesis z = h of the sweep, each selected view is warped onto the horizontal plane z = h by
// the homography of that plane (undistorted, downscaled frames); a cell's photo-consistency is
// the mean normalised cross-correlation (window of `window` cells) of the views against their
// mean. The best height per cell is refined by a parabola through the neighbouring hypotheses;
// cells seen by too few views, or whose best correlation is weak, are dropped. The height map
// is then cleaned up (height_map.h).
#pragma once

namespace jointdq::reconstruct {

// The automatic NCC window (DenseOptions::window = 0): the odd number of cells nearest
// window_mm / cell, from 5 to 7 (7 below 0.5 mm cells at 3 mm; fewer than 5 is too noisy).
[[nodiscard]] int AutoWindowCells(double cell, double window_mm);

}  // namespace jointdq::reconstruct
