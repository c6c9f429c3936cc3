// The one camera model of jointdq, shared by the renderer (synth) and the reconstruction: an
// OpenCV pinhole (x right, y down, z forward; integer pixel coordinates are pixel centres) with
// two radial distortion terms, and rigid cam_from_world poses (docs/architecture.md).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace jointdq {

struct CameraIntrinsics {
  int width = 0, height = 0;  // picture size in pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0;  // x_d = x (1 + k1 r^2 + k2 r^4), r^2 = x^2 + y^2 (normalised coords)

  // Pixel of a point in camera coordinates (z > 0).
  [[nodiscard]] Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const;
  // Undistorted normalised coordinates (x/z, y/z) of pixel (u, v) (Newton on the radius).
  [[nodiscard]] Eigen::Vector2d Unproject(const Eigen::Vector2d& uv) const;
  // The pixel a distortion-free camera with the same fx, fy, cx, cy would see.
  [[nodiscard]] Eigen::Vector2d Undistort(const Eigen::Vector2d& uv) const;
  // The same camera for a picture resized by `factor` (pixel centres stay pixel centres).
  [[nodiscard]] CameraIntrinsics Scaled(double factor) const;
  // Positive size and focal lengths, every number finite.
  [[nodiscard]] bool Valid() const;
};

// cam_from_world as a rigid 4x4 transform.
using Pose = Eigen::Isometry3d;

[[nodiscard]] Eigen::Vector3d CameraCenter(const Pose& cam_from_world);

}  // namespace jointdq
