// Bundle adjustment with Ceres: poses (angle-axis + translation), points, and optionally each
// camera's focal length and radial distortion k1, k2 (principal point fixed; of several
// cameras, one seen in fewer than 3 frames stays fixed).
#pragma once

namespace jointdq::reconstruct {

struct Reconstruction;

struct BundleOptions {
  bool refine_focal = false;
  bool refine_distortion = false;
  int max_iterations = 50;
  double huber_px = 2.0;  // robust loss scale
  void Check() const;     // throws InputError
};

// Refines `rec` in place, on one thread (repeatable). The first registered frame's pose is held
// fixed (gauge).
void BundleAdjust(Reconstruction& rec, const BundleOptions& options);

}  // namespace jointdq::reconstruct
