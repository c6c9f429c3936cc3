// Phone-like cameras (the model of core/camera.h) and handheld trajectories along the joint.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "synth/scene.h"

namespace jointdq::synth {

// A phone camera for a picture of `width` x `height`: fx about 1500 px at 1920 wide.
[[nodiscard]] CameraIntrinsics PhoneIntrinsics(int width, int height);

struct TrajectoryOptions {
  int num_frames = 50;
  double x_start_mm = -60;  // first and last look-at points along the joint
  double x_end_mm = 560;
  double min_height_mm = 300;
  double max_height_mm = 800;
  double max_tilt_deg = 25;  // optical axis from the vertical
  // > 0: the look-at point also weaves across the joint, +-weave_mm, four times over the sweep
  // (a sweep that sees the groove's rims from either side, not only along them)
  double weave_mm = 0;
  // != 0: the camera walks beside the joint, this far to one side (+y or -y), and looks back at
  // it, tilted atan(|side_mm| / height) from the vertical (a one-sided sweep: one wall of the
  // groove in view, the other hidden). Replaces the random tilt; max_tilt_deg does not apply.
  double side_mm = 0;
  double jitter_mm = 2.0;  // hand shake, per frame
  double jitter_deg = 0.4;
  void Check() const;  // throws InputError
};

// A handheld sweep along the joint: smooth drift in height, tilt, roll and lateral offset, plus
// per-frame shake. Deterministic in `seed`.
[[nodiscard]] std::vector<Pose> HandheldTrajectory(std::uint64_t seed,
                                                   const TrajectoryOptions& options);

// A camera at `height_mm` above the look-at point `target` (on z = 0), its optical axis tilted
// `tilt_rad` from the vertical towards azimuth `tilt_azimuth_rad`, image x axis turned `yaw_rad`
// from world x, then rolled by `roll_rad`.
[[nodiscard]] Pose LookAtPose(const Eigen::Vector3d& target, double height_mm, double tilt_rad,
                              double tilt_azimuth_rad, double yaw_rad, double roll_rad);

// The part of the slab plane z = 0 seen by any of the cameras, padded by `pad_mm` and clipped to
// `limit`.
[[nodiscard]] Box2 GroundFootprint(const std::vector<Pose>& poses,
                                   const CameraIntrinsics& intrinsics, double pad_mm,
                                   const Box2& limit);

}  // namespace jointdq::synth
