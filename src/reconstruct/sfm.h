// Incremental structure from motion: tracks from pairwise matches, a two-view start from the
// essential matrix, registration of further frames by PnP RANSAC, triangulation, and bundle
// adjustment with Ceres after each growth step.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/colored_mesh.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/features.h"
#include "reconstruct/geometry.h"

namespace jointdq::reconstruct {

struct Observation {
  int frame = 0;
  int keypoint = 0;
};

// One physical point seen in several frames (at most one keypoint per frame).
struct Track {
  std::vector<Observation> observations;
  std::vector<char> rejected;  // per observation: an outlier, not used
  bool triangulated = false;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Rgb8 color;
};

struct Reconstruction {
  FrameCameras cameras;  // the intrinsics of each frame's camera (full resolution)
  std::vector<std::optional<Pose>> cam_from_world;  // per input frame; empty if unregistered
  std::vector<Track> tracks;
  std::vector<std::vector<Eigen::Vector2d>> keypoints;  // per frame, full-resolution pixels

  [[nodiscard]] int NumRegistered() const;
  [[nodiscard]] int NumPoints() const;  // triangulated tracks
  // Mean and count of the reprojection errors (px) of the used observations.
  [[nodiscard]] double MeanReprojectionError(int* count = nullptr) const;
  // Applies `s` to points and poses (the world changes, the pictures do not).
  void Transform(const Similarity3& s);
};

struct SfmOptions {
  int min_pnp_inliers = 20;            // a frame needs this many 2D-3D inliers to be registered
  double pnp_ransac_px = 3.0;          // PnP RANSAC threshold, full-resolution px
  double max_reprojection_px = 3.0;    // observations above this after BA are rejected
  double min_triangulation_deg = 1.0;  // a new point needs rays this far apart
  int min_init_points = 50;            // the starting pair must triangulate this many points
  bool refine_focal = true;            // in the final bundle adjustments (a camera's intrinsics
                                       // are refined only when it took 3 or more of the frames)
  bool refine_distortion = true;       // k1, k2 in the final bundle adjustments
  int threads = 2;
  std::function<void(int registered)> on_registered;  // progress; may be empty
  void Check() const;                                 // throws InputError
};

struct SfmStats {
  double bundle_seconds = 0;
  int bundle_runs = 0;
  int init_i = -1, init_j = -1;
};

// Builds a reconstruction of the frames with features `features` and verified pairs `pairs`.
// Throws InputError when no pair of frames overlaps enough to start.
[[nodiscard]] Reconstruction IncrementalSfm(const std::vector<FrameFeatures>& features,
                                            const std::vector<PairMatches>& pairs,
                                            const FrameCameras& cameras, const SfmOptions& options,
                                            SfmStats* stats);

}  // namespace jointdq::reconstruct
