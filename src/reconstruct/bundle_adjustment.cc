#include "reconstruct/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <array>
#include <vector>

#include "core/error.h"
#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {
namespace {

constexpr int kMinFramesToRefineCamera = 3;

// Residual of one observation; intrinsics block = {f, k1, k2}, fy = aspect * f.
struct ReprojectionCost {
  double u, v, cx, cy, aspect;
  template <typename T>
  bool operator()(const T* pose, const T* intr, const T* point, T* residual) const {
    T p[3];
    ceres::AngleAxisRotatePoint(pose, point, p);
    p[0] += pose[3];
    p[1] += pose[4];
    p[2] += pose[5];
    const T x = p[0] / p[2], y = p[1] / p[2];
    const T r2 = x * x + y * y;
    const T d = T(1) + intr[1] * r2 + intr[2] * r2 * r2;
    residual[0] = intr[0] * x * d + T(cx) - T(u);
    residual[1] = T(aspect) * intr[0] * y * d + T(cy) - T(v);
    return true;
  }
};

// The same residual for a camera whose intrinsics stay fixed: they are constants, not a
// parameter block, so automatic differentiation carries 9 derivatives instead of 12 (the values
// are the same to the last bit: a constant block's derivatives were zeros).
struct FixedCameraReprojectionCost {
  double u, v, cx, cy, aspect, f, k1, k2;
  template <typename T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    const T intr[3] = {T(f), T(k1), T(k2)};
    return ReprojectionCost{u, v, cx, cy, aspect}(pose, intr, point, residual);
  }
};

}  // namespace

void BundleOptions::Check() const {
  if (max_iterations < 1) throw InputError("bundle adjustment needs at least 1 iteration");
  if (!(huber_px > 0)) throw InputError("the bundle adjustment's robust loss scale must be > 0 px");
}

void BundleAdjust(Reconstruction& rec, const BundleOptions& options) {
  options.Check();
  const int n = static_cast<int>(rec.cam_from_world.size());
  std::vector<std::array<double, 6>> poses(n);
  for (int f = 0; f < n; ++f) {
    if (!rec.cam_from_world[f]) continue;
    const Eigen::Matrix3d r = rec.cam_from_world[f]->linear();
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(r.data()), poses[f].data());
    for (int k = 0; k < 3; ++k) poses[f][3 + k] = rec.cam_from_world[f]->translation()(k);
  }
  // One {f, k1, k2} block per camera; fy = aspect * f keeps each camera's aspect.
  const int cameras = rec.cameras.NumCameras();
  std::vector<std::array<double, 3>> intr(static_cast<size_t>(cameras));
  std::vector<double> aspect(static_cast<size_t>(cameras));
  for (int c = 0; c < cameras; ++c) {
    const CameraIntrinsics& k = rec.cameras.cameras[static_cast<size_t>(c)];
    intr[static_cast<size_t>(c)] = {k.fx, k.k1, k.k2};
    aspect[static_cast<size_t>(c)] = k.fy / k.fx;
  }

  // The frames with observations, and each camera's count of them.
  std::vector<char> used_frame(n, 0);
  for (const Track& t : rec.tracks) {
    if (!t.triangulated) continue;
    for (size_t o = 0; o < t.observations.size(); ++o) {
      const Observation& ob = t.observations[o];
      if (!t.rejected[o] && rec.cam_from_world[ob.frame]) used_frame[ob.frame] = 1;
    }
  }
  std::vector<int> frames_of_camera(static_cast<size_t>(cameras), 0);
  for (int f = 0; f < n; ++f) {
    if (used_frame[f]) ++frames_of_camera[static_cast<size_t>(rec.cameras.camera_of_frame[f])];
  }
  // Beside other cameras, one that took only one or two of the frames keeps its intrinsics: so
  // few views cannot separate its focal length from their distance.
  std::vector<char> fixed_camera(static_cast<size_t>(cameras), 0);
  for (int c = 0; c < cameras; ++c) {
    fixed_camera[static_cast<size_t>(c)] =
        (!options.refine_focal && !options.refine_distortion) ||
        (cameras > 1 && frames_of_camera[static_cast<size_t>(c)] < kMinFramesToRefineCamera);
  }

  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::HuberLoss(options.huber_px);
  for (Track& t : rec.tracks) {
    if (!t.triangulated) continue;
    for (size_t o = 0; o < t.observations.size(); ++o) {
      const Observation& ob = t.observations[o];
      if (t.rejected[o] || !rec.cam_from_world[ob.frame]) continue;
      const Eigen::Vector2d& uv = rec.keypoints[ob.frame][ob.keypoint];
      const auto c = static_cast<size_t>(rec.cameras.camera_of_frame[ob.frame]);
      const CameraIntrinsics& k = rec.cameras.cameras[c];
      if (fixed_camera[c]) {
        auto* cost = new ceres::AutoDiffCostFunction<FixedCameraReprojectionCost, 2, 6, 3>(
            new FixedCameraReprojectionCost{uv.x(), uv.y(), k.cx, k.cy, aspect[c], intr[c][0],
                                            intr[c][1], intr[c][2]});
        problem.AddResidualBlock(cost, loss, poses[ob.frame].data(), t.xyz.data());
      } else {
        auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 6, 3, 3>(
            new ReprojectionCost{uv.x(), uv.y(), k.cx, k.cy, aspect[c]});
        problem.AddResidualBlock(cost, loss, poses[ob.frame].data(), intr[c].data(), t.xyz.data());
      }
    }
  }
  if (problem.NumResidualBlocks() == 0) return;
  for (int f = 0; f < n; ++f) {
    if (!used_frame[f]) continue;
    problem.SetParameterBlockConstant(poses[f].data());  // the gauge: the first used frame
    break;
  }
  for (int c = 0; c < cameras; ++c) {
    double* block = intr[static_cast<size_t>(c)].data();
    if (fixed_camera[static_cast<size_t>(c)] || !problem.HasParameterBlock(block)) continue;
    std::vector<int> fixed;
    if (!options.refine_focal) fixed.push_back(0);
    if (!options.refine_distortion) {
      fixed.push_back(1);
      fixed.push_back(2);
    }
    if (!fixed.empty()) problem.SetManifold(block, new ceres::SubsetManifold(3, fixed));
  }
  ceres::Solver::Options so;
  int registered = 0;
  for (int f = 0; f < n; ++f) registered += used_frame[f];
  so.linear_solver_type = registered <= 150 ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
  so.max_num_iterations = options.max_iterations;
  // One thread: Ceres' threaded Schur elimination adds the blocks in whatever order its workers
  // finish, and those last-bit differences would make a re-run of the same video give another
  // model. The same input gives the same JDI.
  so.num_threads = 1;
  so.function_tolerance = 1e-7;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  {
    // A rejected step (a singular Schur block early on) is part of Levenberg-Marquardt, not a
    // problem for the user: keep Ceres' warnings about it off the terminal during the solve.
    const int log_level = FLAGS_minloglevel;
    FLAGS_minloglevel = google::GLOG_ERROR;
    ceres::Solve(so, &problem, &summary);
    FLAGS_minloglevel = log_level;
  }

  for (int f = 0; f < n; ++f) {
    if (!rec.cam_from_world[f] || !used_frame[f]) continue;
    Eigen::Matrix3d r;
    ceres::AngleAxisToRotationMatrix(poses[f].data(), ceres::ColumnMajorAdapter3x3(r.data()));
    Pose p = Pose::Identity();
    p.linear() = r;
    p.translation() = Eigen::Vector3d(poses[f][3], poses[f][4], poses[f][5]);
    rec.cam_from_world[f] = p;
  }
  for (int c = 0; c < cameras; ++c) {
    const auto ci = static_cast<size_t>(c);
    CameraIntrinsics& k = rec.cameras.cameras[ci];
    k.fx = intr[ci][0];
    k.fy = aspect[ci] * intr[ci][0];
    k.k1 = intr[ci][1];
    k.k2 = intr[ci][2];
  }
}

}  // namespace jointdq::reconstruct
