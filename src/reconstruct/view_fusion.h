// Step 3 of the dense surface (dense.h): colours and damage of the mesh's vertices from the
// views.
//
// Every vertex is projected into every registered frame where a ray march over the height field
// says it is visible; its colour is the per-channel weighted median of those views (nearest
// pixel) (taken from the colour-masked frames when given, so the paper's red rule works on the
// mesh), and its `damage` the weighted mean of the views' damage probabilities (multi-view
// voting). A view's weight is how finely it resolves the surface there, cos(incidence) /
// distance^2: the segmenter finds small spalls in the near, nadir views that it misses from
// afar.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

namespace jointdq::reconstruct {

// A view's vote for the colour and damage of a surface point: pixels per unit area of a
// horizontal surface there, cos(incidence) / distance^2 (up to the focal length squared); 0 when
// the camera is not above the point.
[[nodiscard]] double ViewResolutionWeight(const Eigen::Vector3d& camera_center,
                                          const Eigen::Vector3d& point);

// The value at which the cumulative weight of the (value, weight) samples, sorted by value (in
// place), first exceeds half their total; with equal weights the upper median. Throws
// std::invalid_argument when empty.
[[nodiscard]] std::uint8_t WeightedMedian(std::vector<std::pair<std::uint8_t, double>>& samples);

}  // namespace jointdq::reconstruct
