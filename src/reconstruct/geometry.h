// Multi-view geometry on Eigen types: triangulation, similarity transforms (Umeyama) and pose
// comparisons. Poses are cam_from_world rigid transforms (docs/architecture.md).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "core/camera.h"

namespace jointdq::reconstruct {

// Linear (DLT) triangulation from normalised image coordinates (x/z, y/z) seen by cameras
// `cam_from_world`. Needs at least two views.
[[nodiscard]] Eigen::Vector3d TriangulateDlt(const std::vector<Pose>& cam_from_world,
                                             const std::vector<Eigen::Vector2d>& normalised);

// Largest angle (radians) between rays from the camera centres to `point`.
[[nodiscard]] double MaxTriangulationAngle(const std::vector<Eigen::Vector3d>& centers,
                                           const Eigen::Vector3d& point);

// y = scale * rotation * x + translation.
struct Similarity3 {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  [[nodiscard]] Eigen::Vector3d Apply(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
  // The pose of the same camera in the transformed world (camera units scale with the world).
  [[nodiscard]] Pose ApplyToPose(const Pose& cam_from_world) const;
  // this o other (apply other first).
  [[nodiscard]] Similarity3 Compose(const Similarity3& other) const;
};

// Least-squares similarity with dst ~ S(src) (Umeyama 1991). Needs >= 3 non-collinear points.
[[nodiscard]] Similarity3 EstimateSimilarity(const std::vector<Eigen::Vector3d>& src,
                                             const std::vector<Eigen::Vector3d>& dst);

// Angle of the relative rotation between two rotations, in degrees.
[[nodiscard]] double RotationDifferenceDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace jointdq::reconstruct
