// Distance from points to a triangle mesh (accuracy and completeness of a reconstructed surface
// against ground truth), with a uniform grid of buckets so million-triangle meshes stay fast.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "io/colored_mesh.h"

namespace jointdq {

class MeshDistance {
 public:
  // Distances beyond `max_distance` (mesh units) are reported as max_distance.
  MeshDistance(const ColoredMesh& mesh, double max_distance);

  // Euclidean distance to the closest point of any triangle, capped at max_distance.
  [[nodiscard]] double Distance(const Eigen::Vector3d& p) const;

  // The closest point of any triangle, or p itself when none is within max_distance.
  [[nodiscard]] Eigen::Vector3d ClosestPoint(const Eigen::Vector3d& p) const;

  // Axis-aligned bounds of the mesh's vertices.
  [[nodiscard]] const Eigen::Vector3d& lower() const { return lower_; }
  [[nodiscard]] const Eigen::Vector3d& upper() const { return upper_; }

 private:
  [[nodiscard]] long Bucket(int x, int y, int z) const;
  // Closest point (p when none is within max_distance) and its squared distance (capped).
  Eigen::Vector3d Closest(const Eigen::Vector3d& p, double* distance2) const;

  const ColoredMesh& mesh_;
  double max_distance_;
  double bucket_;
  Eigen::Vector3d lower_, upper_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint32_t> start_;      // per bucket, into triangles_ (CSR)
  std::vector<std::uint32_t> triangles_;  // triangle indices
};

// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
[[nodiscard]] Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p,
                                                     const Eigen::Vector3d& a,
                                                     const Eigen::Vector3d& b,
                                                     const Eigen::Vector3d& c);

struct DistanceSummary {
  int count = 0;
  double median = 0, p90 = 0, mean = 0, max = 0;
};
[[nodiscard]] DistanceSummary Summarize(std::vector<double> distances);

}  // namespace jointdq
