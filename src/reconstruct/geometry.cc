#include "reconstruct/geometry.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace jointdq::reconstruct {

Eigen::Vector3d TriangulateDlt(const std::vector<Pose>& cam_from_world,
                               const std::vector<Eigen::Vector2d>& normalised) {
  const size_t n = cam_from_world.size();
  if (n < 2 || normalised.size() != n) throw std::invalid_argument("TriangulateDlt: need 2 views");
  Eigen::MatrixXd a(2 * n, 4);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 4> p = cam_from_world[i].matrix().topRows<3>();
    a.row(2 * i) = normalised[i].x() * p.row(2) - p.row(0);
    a.row(2 * i + 1) = normalised[i].y() * p.row(2) - p.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  return x.head<3>() / x(3);
}

double MaxTriangulationAngle(const std::vector<Eigen::Vector3d>& centers,
                             const Eigen::Vector3d& point) {
  double best = 0;
  for (size_t i = 0; i < centers.size(); ++i) {
    const Eigen::Vector3d a = (centers[i] - point).normalized();
    for (size_t j = i + 1; j < centers.size(); ++j) {
      const Eigen::Vector3d b = (centers[j] - point).normalized();
      best = std::max(best, std::acos(std::clamp(a.dot(b), -1.0, 1.0)));
    }
  }
  return best;
}

Pose Similarity3::ApplyToPose(const Pose& cam_from_world) const {
  // X = R^T (X' - t) / s, so s x_cam = R_c R^T X' - R_c R^T t + s t_c.
  Pose out = Pose::Identity();
  out.linear() = cam_from_world.linear() * rotation.transpose();
  out.translation() = scale * cam_from_world.translation() - out.linear() * translation;
  return out;
}

Similarity3 Similarity3::Compose(const Similarity3& other) const {
  Similarity3 c;
  c.scale = scale * other.scale;
  c.rotation = rotation * other.rotation;
  c.translation = scale * (rotation * other.translation) + translation;
  return c;
}

Similarity3 EstimateSimilarity(const std::vector<Eigen::Vector3d>& src,
                               const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size() || src.size() < 3) {
    throw std::invalid_argument("EstimateSimilarity: need >= 3 point pairs");
  }
  Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
  for (size_t i = 0; i < src.size(); ++i) {
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  const Eigen::Matrix4d m = Eigen::umeyama(a, b, true);
  Similarity3 s;
  s.scale = m.topLeftCorner<3, 3>().col(0).norm();
  s.rotation = m.topLeftCorner<3, 3>() / s.scale;
  s.translation = m.topRightCorner<3, 1>();
  return s;
}

double RotationDifferenceDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(a.transpose() * b));
  return std::abs(aa.angle()) * 180.0 / M_PI;
}

}  // namespace jointdq::reconstruct
