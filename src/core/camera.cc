#include "core/camera.h"

#include <cmath>

namespace jointdq {

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& p_cam) const {
  const double x = p_cam.x() / p_cam.z(), y = p_cam.y() / p_cam.z();
  const double r2 = x * x + y * y;
  const double d = 1 + k1 * r2 + k2 * r2 * r2;
  return {fx * x * d + cx, fy * y * d + cy};
}

Eigen::Vector2d CameraIntrinsics::Unproject(const Eigen::Vector2d& uv) const {
  const double xd = (uv.x() - cx) / fx, yd = (uv.y() - cy) / fy;
  if (k1 == 0 && k2 == 0) return {xd, yd};
  // Newton iterations on r_d = r (1 + k1 r^2 + k2 r^4).
  const double rd = std::hypot(xd, yd);
  double r = rd;
  for (int it = 0; it < 20; ++it) {
    const double r2 = r * r;
    const double f = r * (1 + k1 * r2 + k2 * r2 * r2) - rd;
    const double df = 1 + 3 * k1 * r2 + 5 * k2 * r2 * r2;
    const double step = f / df;
    r -= step;
    if (std::abs(step) < 1e-14) break;
  }
  const double scale = rd > 0 ? r / rd : 1.0;
  return {xd * scale, yd * scale};
}

Eigen::Vector2d CameraIntrinsics::Undistort(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d n = Unproject(uv);
  return {fx * n.x() + cx, fy * n.y() + cy};
}

CameraIntrinsics CameraIntrinsics::Scaled(double factor) const {
  CameraIntrinsics s = *this;
  s.width = static_cast<int>(std::lround(width * factor));
  s.height = static_cast<int>(std::lround(height * factor));
  s.fx = fx * factor;
  s.fy = fy * factor;
  s.cx = (cx + 0.5) * factor - 0.5;
  s.cy = (cy + 0.5) * factor - 0.5;
  return s;
}

bool CameraIntrinsics::Valid() const {
  return width > 0 && height > 0 && std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0 &&
         std::isfinite(cx) && std::isfinite(cy) && std::isfinite(k1) && std::isfinite(k2);
}

Eigen::Vector3d CameraCenter(const Pose& cam_from_world) {
  return cam_from_world.inverse().translation();
}

}  // namespace jointdq
