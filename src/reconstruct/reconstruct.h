// jointdq reconstruct: frames -> structure from motion -> metric scale -> slab alignment ->
// dense surface (docs/reconstruct.md). Writes cameras.json, sparse.ply, mesh.ply and recon.json
// into the output folder.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "reconstruct/alignment.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/dense.h"
#include "reconstruct/features.h"
#include "reconstruct/frames.h"
#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {

struct ReconstructOptions {
  std::filesystem::path input;                 // a folder of images (used as given) or a video file
  std::filesystem::path out_dir;               // created if missing
  std::optional<CameraIntrinsics> intrinsics;  // none: guessed, focal and k1, k2 refined
  bool refine_given_intrinsics = false;        // also refine focal and k1, k2 of given intrinsics
  double marker_mm = 0;                        // > 0: AprilTag tag36h11 side (black square) in mm
  std::map<int, double> marker_mm_by_id;       // per-id sides (override marker_mm)
  double marker_max_spread = 0.03;  // markers disagreeing on the scale by more are refused
  double assume_length_mm = 0;      // > 0: scale the observed joint length to this
  int min_frames = 3;               // fewer input frames are refused
  int exhaustive_up_to = 30;        // image folders of at most this many frames: match all pairs
  int exhaustive_features = 8000;   // features per frame when all pairs are matched (photo
                                    // sets have wide baselines); 0: features.max_features
  FeatureOptions features;
  MatchOptions matching;
  SfmOptions sfm;
  VideoKeyframeOptions video;
  bool dense = true;                      // build mesh.ply
  DenseOptions dense_options;             // band and depth in mm; ignored without a metric scale
  double band_mm = 100;                   // metric runs keep |y| <= this (0: everything seen)
  double max_depth_mm = 60;               // metric runs sweep no deeper than this below the slab
  std::filesystem::path colors_dir;       // colour-masked frames (<stem>.png), for vertex colours
  std::filesystem::path probability_dir;  // damage probability maps (<stem>.png), for `damage`
  std::string sfm_backend = "builtin";    // builtin, or colmap (Debian's colmap command line)
  // Metric runs warn when the cameras' median height above the slab exceeds this (0: never).
  // From higher up each spall is fewer pixels and the damage beside the sawcut groove is lost
  // (docs/validation.md, "The camera's height": joints filmed from 330-470 mm against 0.6-0.8 m).
  double max_camera_height_mm = 550;
  int threads = 2;
  bool quiet = false;  // no progress display

  // Throws InputError naming the offending option.
  void Check() const;
};

struct ReconstructResult {
  int frames_in = 0;
  int frames_registered = 0;
  int points = 0;
  double mean_reprojection_px = 0;
  std::string scale_source;  // "markers", "assumed-length" or "none"
  double mm_per_unit = 0;    // 0 when not metric
  double scale_relative_uncertainty = 0;
  std::vector<std::string> warnings;
  std::map<std::string, double> seconds;  // per step, and "total"
  CameraIntrinsics intrinsics;            // refined
  std::vector<std::filesystem::path> frames;
  std::vector<std::optional<Pose>> cam_from_world;  // aligned world (mm when metric)
  int mesh_vertices = 0, mesh_faces = 0;            // 0 when no mesh was written
  // Registered cameras' heights above the slab plane (aligned z; mm when metric).
  double camera_height_median = 0, camera_height_min = 0, camera_height_max = 0;
};

// Runs the whole stage and writes its files. Throws InputError on unusable input.
ReconstructResult RunReconstruct(const ReconstructOptions& options);

}  // namespace jointdq::reconstruct
