// The camera model of the reconstruction: OpenCV pinhole with two radial terms, the same model
// as synth's scene.json (integer pixel coordinates are pixel centres).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>

namespace jointdq::reconstruct {

struct CameraIntrinsics {
  int width = 0, height = 0;  // picture size in pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0;  // x_d = x (1 + k1 r^2 + k2 r^4), r^2 = x^2 + y^2 (normalised coords)

  // Pixel of a point in camera coordinates (z > 0).
  [[nodiscard]] Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const;
  // Undistorted normalised coordinates (x/z, y/z) of pixel (u, v) (fixed-point inversion).
  [[nodiscard]] Eigen::Vector2d Unproject(const Eigen::Vector2d& uv) const;
  // The pixel a distortion-free camera with the same fx, fy, cx, cy would see.
  [[nodiscard]] Eigen::Vector2d Undistort(const Eigen::Vector2d& uv) const;
  // The same camera for a picture resized by `factor` (pixel centres stay pixel centres).
  [[nodiscard]] CameraIntrinsics Scaled(double factor) const;
  [[nodiscard]] bool Valid() const;
};

// A guess for a camera with unknown focal length: f = 1.2 x max(width, height) (COLMAP's
// default), principal point at the picture centre, no distortion.
[[nodiscard]] CameraIntrinsics GuessIntrinsics(int width, int height);

// Reads intrinsics from `path`: a 3x3 camera matrix as text (K.txt: nine numbers), or JSON
// with an "intrinsics" object {fx, fy, cx, cy[, k1, k2, width, height]} (scene.json,
// cameras.json) or such an object at the top level. Width and height, when absent, stay 0 and
// are taken from the frames. Throws InputError on anything else.
[[nodiscard]] CameraIntrinsics ReadIntrinsicsFile(const std::filesystem::path& path);

}  // namespace jointdq::reconstruct
