// jointdq reconstruct: frames -> structure from motion -> metric scale -> slab alignment ->
// dense surface (docs/reconstruct.md). Writes cameras.json, sparse.ply, mesh.ply and recon.json
// into the output folder and returns the same as a typed ReconstructResult.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "reconstruct/alignment.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/dense.h"
#include "reconstruct/features.h"
#include "reconstruct/frames.h"
#include "reconstruct/orientation.h"
#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {

// The structure-from-motion engine: jointdq's own (sfm.h) or Debian's colmap command line.
enum class SfmBackend { kBuiltin, kColmap };
[[nodiscard]] const char* SfmBackendName(SfmBackend backend);  // "builtin", "colmap"
// Every backend by its name (for the command line's --sfm).
[[nodiscard]] std::map<std::string, SfmBackend> SfmBackendsByName();
// Throws InputError naming --sfm for anything but "builtin" or "colmap".
[[nodiscard]] SfmBackend ParseSfmBackend(const std::string& name);

struct ReconstructOptions {
  std::filesystem::path input;  // a folder of images or a video file
  // The frames already listed and oriented by the caller (jointdq run: the frames it segmented),
  // read as listed with their orientation recorded as given; none: listed from `input` and
  // oriented here (OrientFrames: frames held either way up, turned into out_dir/frames).
  std::optional<OrientedFrames> oriented_frames;
  std::filesystem::path out_dir;  // created if missing
  // none: from EXIF or guessed, focal and k1, k2 refined. Given, they describe the one camera
  // of every frame (refused when the frames come from several).
  std::optional<CameraIntrinsics> intrinsics;
  bool refine_given_intrinsics = false;   // also refine focal and k1, k2 of given intrinsics
  double marker_mm = 0;                   // > 0: AprilTag tag36h11 side (black square) in mm
  std::map<int, double> marker_mm_by_id;  // per-id sides (override marker_mm)
  double marker_max_spread = 0.03;        // markers disagreeing on the scale by more are refused
  double assume_length_mm = 0;            // > 0: scale the observed joint length to this
  int min_frames = 3;                     // fewer input frames are refused
  int exhaustive_up_to = 30;       // image folders of at most this many frames: match all pairs
  int exhaustive_features = 8000;  // features per frame when all pairs are matched (photo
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
  // When set, called on the calling thread once the cameras are solved, before colors_dir and
  // probability_dir are listed and read: a caller still writing them (jointdq run segments the
  // frames beside the reconstruction) finishes there. Its exception ends the run. Unset, the two
  // folders are checked before the long steps.
  std::function<void()> await_colors;
  SfmBackend sfm_backend = SfmBackend::kBuiltin;
  // Metric runs warn when the cameras' median height above the slab exceeds this (0: never).
  // From higher up each spall is fewer pixels and the damage beside the sawcut groove is lost
  // (docs/validation.md, "The camera's height": joints filmed from 330-470 mm against 0.6-0.8 m).
  double max_camera_height_mm = 550;
  // Metric runs whose sawcut groove was found warn when the cameras looked at it from one side,
  // a median more than this from the vertical across the joint (SweepSide::OneSided; 0: never).
  // All the views then look across the groove from the same side: its middle is built as a
  // ridge and its walls count as damage (docs/validation.md, "The 3D stage alone on twelve
  // joints": a one-sided sweep at 24 degrees read 1.95 points high with perfect masks; the
  // sweeps along the joint lay at 2-15 degrees).
  double max_across_deg = 20;
  // true: no metric scale is refused (NoMetricScale) as soon as the cameras are solved, before
  // the dense surface is built; false: the outputs are written in arbitrary units, with a warning.
  bool require_metric = false;
  int threads = 2;
  bool quiet = false;  // no progress display

  // Throws InputError naming the offending option.
  void Check() const;
};

// Thrown by RunReconstruct when ReconstructOptions::require_metric is set and neither markers
// of a known size nor an assumed length gave the model a scale in mm.
class NoMetricScale : public InputError {
 public:
  using InputError::InputError;
};

// A scale marker's black square, triangulated, in the aligned world (mm when metric).
struct ReconstructedMarker {
  int id = 0;
  int views = 0;  // registered frames it was triangulated from
  std::array<Eigen::Vector3d, 4> corners_world;
};

// The dense surface's grid, as recon.json's "dense" records it (DenseResult without the grids).
struct DenseSummary {
  double cell = 0;                      // world units
  int grid_width = 0, grid_height = 0;  // cells along x and y
  double x0 = 0, y0 = 0;                // world position of cell (0, 0)
  double z_min = 0, z_max = 0, z_step = 0;
  int window = 0, groove_window = 0;  // NCC windows, cells
  int valid_cells = 0, filled_cells = 0;
  int sweep_views = 0, color_views = 0;
  std::string colors;  // where vertex colours came from: "frames" or "colour-masked frames"
  std::string damage;  // "probability maps" or "none"
};

// The stage's typed result: what RunReconstruct returns and what WriteReconstructResult puts in
// cameras.json and recon.json (docs/reconstruct.md), so a later stage reads the same struct
// whether the stage ran now or earlier. The world is the aligned slab frame: x along the joint,
// y across it (0 on the sawcut groove when found), z up (0 on the slab); mm when metric.
struct ReconstructResult {
  std::filesystem::path input;
  SfmBackend sfm_backend = SfmBackend::kBuiltin;
  int frames_in = 0;
  int frames_registered = 0;
  int points = 0;
  int observations = 0;  // used observations of the triangulated points
  double mean_reprojection_px = 0;
  // The cameras, refined (full resolution); camera_of_frame is parallel to `frames`. One camera
  // unless the frames came from several (docs/reconstruct.md, "Frames from more than one camera").
  FrameCameras cameras;
  // "given", "guessed" or "exif: ..."; with several cameras "camera 1: ...; camera 2: ...".
  std::string intrinsics_source;
  std::string scale_source;  // "markers", "assumed-length" or "none"
  double mm_per_unit = 0;    // mm per SfM model unit; 0 when not metric
  double scale_relative_uncertainty = 0;
  std::vector<ReconstructedMarker> markers;
  // Slab alignment: plane inliers and rms (world units), and how x was chosen.
  int plane_inliers = 0;
  double plane_rms = 0;
  std::string joint_direction;
  double groove_width_mm = 0;  // the sawcut groove's measured width; 0: not found or not metric
  std::optional<DenseSummary> dense;      // none when the dense step was off
  int mesh_vertices = 0, mesh_faces = 0;  // 0 when no mesh.ply was written
  // Registered cameras' heights above the slab plane (aligned z; mm when metric).
  double camera_height_median = 0, camera_height_min = 0, camera_height_max = 0;
  // The input frames and their poses (empty when not registered). Read back from cameras.json,
  // only the registered frames are listed.
  std::vector<std::filesystem::path> frames;
  std::vector<std::optional<Pose>> cam_from_world;
  // How each frame was oriented (parallel to `frames`; empty when not recorded).
  std::vector<FrameOrientation> orientation;
  int starting_pair_i = -1, starting_pair_j = -1;  // the built-in SfM's two-view start
  int bundle_adjustments = 0;
  std::vector<std::string> warnings;
  std::map<std::string, double> seconds;  // per step, and "total"

  [[nodiscard]] bool Metric() const { return mm_per_unit > 0; }
  // The first camera's intrinsics (the only one's, for a video or one phone's photos).
  [[nodiscard]] const CameraIntrinsics& FirstCamera() const { return cameras.cameras.at(0); }
};

// cameras.json (format jointdq-cameras) and recon.json (jointdq-recon) in `dir`, atomically.
void WriteReconstructResult(const std::filesystem::path& dir, const ReconstructResult& result);
// Reads them back. Throws FileError naming the file when one is missing, unreadable, or not of
// its format.
[[nodiscard]] ReconstructResult ReadReconstructResult(const std::filesystem::path& dir);

// Runs the whole stage and writes its files. Throws InputError on unusable input.
ReconstructResult RunReconstruct(const ReconstructOptions& options);

}  // namespace jointdq::reconstruct
