// Slab alignment: the slab plane by RANSAC becomes z = 0 with the cameras above it (z up), and
// the joint direction becomes x.
//
// Joint direction (first version): a phone video of a joint is filmed along it, so x is the
// principal direction of the camera centres projected on the slab plane, oriented from the first
// registered frame to the last. The origin in y is the median y of the points clearly below the
// slab (groove and spalls), when there are at least 10, else the mean of the camera path; the
// origin in x is the smallest x of the slab inliers' 2nd percentile.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "reconstruct/geometry.h"
#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {

struct AlignmentOptions {
  double plane_threshold = 1.0;  // RANSAC inlier distance, in model units
  int iterations = 500;
  double below_slab = 3.0;  // points this far below the plane count as groove or damage
  std::uint64_t seed = 1;
  void Check() const;  // throws InputError
};

struct SlabAlignment {
  Similarity3 world_from_model;  // rotation + translation (scale 1)
  int plane_inliers = 0;
  double plane_rms = 0;      // model units
  std::string joint_method;  // how x was chosen
  bool cameras_above = true;
};

// Throws InputError when there are fewer than 10 points or 2 cameras.
[[nodiscard]] SlabAlignment AlignToSlab(const Reconstruction& rec, const AlignmentOptions& options);

// Observed joint length: the 2nd to 98th percentile range in x of the slab inliers within
// `band` of y = 0, after the alignment (model units).
[[nodiscard]] double ObservedJointLength(const Reconstruction& aligned, double plane_threshold,
                                         double band);

// Where the cameras looked at the sawcut groove from, in the groove-aligned world (x along the
// groove, y = 0 on it, z up from the slab).
struct SweepSide {
  // Median over the cameras of the angle from the vertical at which each sees the groove across
  // the joint, atan(|y| / z) (degrees): about 0 for a camera over the sawcut.
  double median_across_deg = 0;
  double one_side_share = 0;  // the larger share of the cameras on one side (y > 0 or y < 0)
  // More than `max_across_deg` from the vertical and 90 % or more of the cameras on one side:
  // every view looks across the groove from the same side and none sees into it.
  [[nodiscard]] bool OneSided(double max_across_deg) const {
    return median_across_deg > max_across_deg && one_side_share >= 0.9;
  }
};

// Of camera centres above the slab (z > 0; others are left out). All zero without any.
[[nodiscard]] SweepSide MeasureSweepSide(const std::vector<Eigen::Vector3d>& camera_centres);

}  // namespace jointdq::reconstruct
