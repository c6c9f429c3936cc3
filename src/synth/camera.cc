#include "synth/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "synth/random.h"

namespace jointdq::synth {
namespace {
constexpr double kDeg = std::numbers::pi / 180;
}

CameraIntrinsics PhoneIntrinsics(int width, int height) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 1500.0 * width / 1920.0;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  return k;
}

Pose LookAtPose(const Eigen::Vector3d& target, double height_mm, double tilt_rad,
                double tilt_azimuth_rad, double yaw_rad, double roll_rad) {
  // Looking straight down with image x along world x: camera axes in world coordinates.
  Eigen::Matrix3d down;
  down.col(0) = Eigen::Vector3d(1, 0, 0);   // image right
  down.col(1) = Eigen::Vector3d(0, -1, 0);  // image down
  down.col(2) = Eigen::Vector3d(0, 0, -1);  // forward
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Vector3d tilt_axis(-std::sin(tilt_azimuth_rad), std::cos(tilt_azimuth_rad), 0);
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(tilt_rad, tilt_axis).matrix();
  const Eigen::Matrix3d roll = Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Matrix3d world_from_cam = tilt * yaw * down * roll;
  const Eigen::Vector3d forward = world_from_cam.col(2);
  const Eigen::Vector3d center = target - forward * (height_mm / -forward.z());
  Pose world_from_cam_pose = Pose::Identity();
  world_from_cam_pose.linear() = world_from_cam;
  world_from_cam_pose.translation() = center;
  return world_from_cam_pose.inverse();
}

void TrajectoryOptions::Check() const {
  if (num_frames < 1) throw InputError("--frames must be at least 1");
  if (!(x_end_mm >= x_start_mm)) throw InputError("the sweep must end at or after its start");
  if (!(min_height_mm > 0) || !(max_height_mm >= min_height_mm)) {
    throw InputError("the camera heights must be > 0 mm, the maximum no lower than the minimum");
  }
  if (!(max_tilt_deg >= 0 && max_tilt_deg < 90))
    throw InputError("the tilt must be in [0, 90) deg");
  if (!(weave_mm >= 0) || !(jitter_mm >= 0) || !(jitter_deg >= 0)) {
    throw InputError("--weave-mm and the hand shake must be >= 0");
  }
  if (!(std::abs(side_mm) <= 400)) throw InputError("--side-mm must be between -400 and 400");
}

std::vector<Pose> HandheldTrajectory(std::uint64_t seed, const TrajectoryOptions& o) {
  o.Check();
  Rng rng(seed);
  const double height = rng.Uniform(o.min_height_mm, o.max_height_mm);
  const double tilt = rng.Uniform(0.2, 1.0) * o.max_tilt_deg * kDeg;
  const double tilt_azimuth = rng.Uniform(0, 2 * std::numbers::pi);
  const double yaw = rng.Uniform(-10, 10) * kDeg;
  const double roll = rng.Uniform(-6, 6) * kDeg;
  const double lateral = rng.Uniform(-0.1, 0.1) * height;
  // Slow sways: a few cycles over the sweep, random phases.
  const double ph[6] = {rng.Uniform(0, 6.3), rng.Uniform(0, 6.3), rng.Uniform(0, 6.3),
                        rng.Uniform(0, 6.3), rng.Uniform(0, 6.3), rng.Uniform(0, 6.3)};
  const double cycles = rng.Uniform(0.7, 2.0);
  std::vector<Pose> poses;
  for (int k = 0; k < o.num_frames; ++k) {
    const double t = o.num_frames > 1 ? static_cast<double>(k) / (o.num_frames - 1) : 0.5;
    const double w = 2 * std::numbers::pi * cycles * t;
    const double h =
        std::clamp(height * (1 + 0.08 * std::sin(w + ph[0])) + rng.Normal(0, o.jitter_mm),
                   o.min_height_mm, o.max_height_mm);
    const Eigen::Vector3d target(
        o.x_start_mm + t * (o.x_end_mm - o.x_start_mm) + rng.Normal(0, o.jitter_mm),
        lateral + 0.05 * height * std::sin(w * 0.7 + ph[1]) +
            o.weave_mm * std::sin(2 * std::numbers::pi * 4 * t) + rng.Normal(0, o.jitter_mm),
        0.0);
    double tk = std::clamp(tilt * (1 + 0.25 * std::sin(w + ph[2])), 0.0, o.max_tilt_deg * kDeg) +
                rng.Normal(0, o.jitter_deg * kDeg);
    double azimuth = tilt_azimuth + 0.3 * std::sin(w * 0.5 + ph[3]);
    if (o.side_mm != 0) {
      // Standing beside the joint: the camera displaced towards +y or -y, looking back at it.
      tk = std::atan(std::abs(o.side_mm) / h) * (1 + 0.05 * std::sin(w + ph[2]));
      azimuth = (o.side_mm > 0 ? 0.5 : -0.5) * std::numbers::pi + 0.1 * std::sin(w * 0.5 + ph[3]);
    }
    poses.push_back(LookAtPose(
        target, h, tk, azimuth,
        yaw + 3 * kDeg * std::sin(w + ph[4]) + rng.Normal(0, o.jitter_deg * kDeg),
        roll + 3 * kDeg * std::sin(w * 0.8 + ph[5]) + rng.Normal(0, o.jitter_deg * kDeg)));
  }
  return poses;
}

Box2 GroundFootprint(const std::vector<Pose>& poses, const CameraIntrinsics& k, double pad_mm,
                     const Box2& limit) {
  Box2 box{1e30, 1e30, -1e30, -1e30};
  for (const Pose& cam_from_world : poses) {
    const Pose world_from_cam = cam_from_world.inverse();
    const Eigen::Vector3d c = world_from_cam.translation();
    const int n = 16;
    for (int e = 0; e < 4 * n; ++e) {
      const double s = static_cast<double>(e % n) / n;
      const int side = e / n;
      const double u = side == 0   ? s * k.width
                       : side == 1 ? k.width
                       : side == 2 ? (1 - s) * k.width
                                   : 0;
      const double v = side == 0   ? 0
                       : side == 1 ? s * k.height
                       : side == 2 ? k.height
                                   : (1 - s) * k.height;
      const Eigen::Vector2d xy = k.Unproject({u - 0.5, v - 0.5});
      const Eigen::Vector3d d = world_from_cam.linear() * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
      // Rays near or above the horizon reach the domain limit.
      const double t = d.z() < -1e-3 ? -c.z() / d.z() : 1e7;
      const Eigen::Vector3d p = c + std::min(t, 1e7) * d;
      box.x0 = std::min(box.x0, p.x());
      box.y0 = std::min(box.y0, p.y());
      box.x1 = std::max(box.x1, p.x());
      box.y1 = std::max(box.y1, p.y());
    }
  }
  box.x0 = std::max(limit.x0, box.x0 - pad_mm);
  box.y0 = std::max(limit.y0, box.y0 - pad_mm);
  box.x1 = std::min(limit.x1, box.x1 + pad_mm);
  box.y1 = std::min(limit.y1, box.y1 + pad_mm);
  return box;
}

}  // namespace jointdq::synth
