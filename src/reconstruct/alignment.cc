#include "reconstruct/alignment.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/error.h"

namespace jointdq::reconstruct {
namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

void AlignmentOptions::Check() const {
  if (!(plane_threshold > 0)) throw InputError("slab alignment: the plane threshold must be > 0");
  if (iterations < 1) throw InputError("slab alignment: at least 1 RANSAC iteration");
  if (!(below_slab >= 0)) throw InputError("slab alignment: the depth below the slab must be >= 0");
}

SlabAlignment AlignToSlab(const Reconstruction& rec, const AlignmentOptions& options) {
  options.Check();
  std::vector<Eigen::Vector3d> pts;
  for (const Track& t : rec.tracks) {
    if (t.triangulated) pts.push_back(t.xyz);
  }
  std::vector<Eigen::Vector3d> centers;
  for (const auto& p : rec.cam_from_world) {
    if (p) centers.push_back(CameraCenter(*p));
  }
  if (pts.size() < 10 || centers.size() < 2) {
    throw InputError("too few points or cameras to find the slab plane");
  }
  // RANSAC on three-point planes.
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, pts.size() - 1);
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0;
  size_t best_count = 0;
  for (int it = 0; it < options.iterations; ++it) {
    const Eigen::Vector3d& a = pts[pick(rng)];
    const Eigen::Vector3d& b = pts[pick(rng)];
    const Eigen::Vector3d& c = pts[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    const double d = -n.dot(a);
    size_t count = 0;
    for (const Eigen::Vector3d& p : pts) count += std::abs(n.dot(p) + d) < options.plane_threshold;
    if (count > best_count) {
      best_count = count;
      best_n = n;
      best_d = d;
    }
  }
  // Least-squares refit on the inliers (smallest principal direction).
  std::vector<Eigen::Vector3d> inliers;
  for (const Eigen::Vector3d& p : pts) {
    if (std::abs(best_n.dot(p) + best_d) < options.plane_threshold) inliers.push_back(p);
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : inliers) mean += p;
  mean /= static_cast<double>(inliers.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : inliers) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0);
  // z up: the cameras look down on the slab.
  double above = 0;
  for (const Eigen::Vector3d& c : centers) above += n.dot(c - mean);
  SlabAlignment out;
  if (above < 0) n = -n;
  // x: principal direction of the camera path in the plane, from the first frame to the last.
  Eigen::Vector3d cmean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : centers) cmean += c;
  cmean /= static_cast<double>(centers.size());
  Eigen::Matrix3d ccov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& c : centers) {
    const Eigen::Vector3d q = (c - cmean) - n * n.dot(c - cmean);
    ccov += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ceig(ccov);
  Eigen::Vector3d x = ceig.eigenvectors().col(2);
  x = (x - n * n.dot(x)).normalized();
  if (x.dot(centers.back() - centers.front()) < 0) x = -x;
  const Eigen::Vector3d y = n.cross(x);
  out.joint_method = "camera path";
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = n.transpose();
  // Origin: on the plane; y from the groove (points well below the slab) or the camera path.
  std::vector<double> below_y, inlier_x;
  for (const Eigen::Vector3d& p : pts) {
    const Eigen::Vector3d q = r * (p - mean);
    if (q.z() < -options.below_slab) below_y.push_back(q.y());
  }
  for (const Eigen::Vector3d& p : inliers) inlier_x.push_back((r * (p - mean)).x());
  double y0 = (r * (cmean - mean)).y();
  if (below_y.size() >= 10) {
    y0 = Percentile(below_y, 0.5);
    out.joint_method = "camera path; y origin from points below the slab";
  }
  const double x0 = Percentile(inlier_x, 0.02);
  out.world_from_model.scale = 1;
  out.world_from_model.rotation = r;
  out.world_from_model.translation = -r * mean - Eigen::Vector3d(x0, y0, 0);
  out.plane_inliers = static_cast<int>(inliers.size());
  double ss = 0;
  for (const Eigen::Vector3d& p : inliers) ss += std::pow(n.dot(p - mean), 2);
  out.plane_rms = std::sqrt(ss / inliers.size());
  out.cameras_above = above != 0;
  return out;
}

double ObservedJointLength(const Reconstruction& aligned, double plane_threshold, double band) {
  std::vector<double> xs;
  for (const Track& t : aligned.tracks) {
    if (t.triangulated && std::abs(t.xyz.z()) < plane_threshold && std::abs(t.xyz.y()) < band) {
      xs.push_back(t.xyz.x());
    }
  }
  if (xs.size() < 10) return 0;
  return Percentile(xs, 0.98) - Percentile(xs, 0.02);
}

SweepSide MeasureSweepSide(const std::vector<Eigen::Vector3d>& camera_centres) {
  std::vector<double> across;
  int positive = 0, negative = 0;
  for (const Eigen::Vector3d& c : camera_centres) {
    if (!(c.z() > 0) || !c.allFinite()) continue;
    across.push_back(std::atan2(std::abs(c.y()), c.z()) * 180 / M_PI);
    positive += c.y() > 0;
    negative += c.y() < 0;
  }
  SweepSide side;
  if (across.empty()) return side;
  std::nth_element(across.begin(), across.begin() + across.size() / 2, across.end());
  side.median_across_deg = across[across.size() / 2];
  side.one_side_share = static_cast<double>(std::max(positive, negative)) / across.size();
  return side;
}

}  // namespace jointdq::reconstruct
