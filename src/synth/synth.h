// jointdq synth: synthetic joints with exact ground truth (see docs/synth.md for the output
// contract).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "synth/camera.h"
#include "synth/camera_effects.h"
#include "synth/scene.h"

namespace jointdq::synth {

// What `--surface` asks for: one of the three surfaces, or a random one (which may also blend
// another surface's look in: SceneRandomOptions::surface).
enum class SurfaceChoice { kSidewalk, kParking, kJpcp, kRandom };

// "sidewalk", "parking", "jpcp" or "random".
[[nodiscard]] std::string_view SurfaceChoiceName(SurfaceChoice choice);
// Throws InputError naming --surface for an unknown name.
[[nodiscard]] SurfaceChoice ParseSurfaceChoice(std::string_view name);
// Every choice by its name (for the command line's --surface).
[[nodiscard]] std::map<std::string, SurfaceChoice> SurfaceChoicesByName();
// The surface a choice fixes; empty for kRandom.
[[nodiscard]] std::optional<Surface> FixedSurface(SurfaceChoice choice);

struct SynthOptions {
  std::filesystem::path out_dir;  // created; replaced if it holds an earlier synth output
  std::uint64_t seed = 1;         // the same seed gives byte-identical output
  SurfaceChoice surface = SurfaceChoice::kRandom;
  int frames = 50;   // frames of the handheld sweep
  int width = 1920;  // picture size in pixels
  int height = 1080;
  bool markers = false;        // AprilTag tag36h11 markers on the slab
  bool video = false;          // also write video.mp4 (H.264, 30 fps)
  int dataset = 0;             // > 0: that many independent single frames instead of a sweep
  bool distortion = false;     // random radial distortion k1, k2 (always on in datasets)
  bool motion_blur = true;     // blur from the camera's motion during the exposure
  int jpeg_quality = -1;       // -1: random 75..95 per run; 0: no JPEG; 1..100: fixed
  double min_height_mm = 300;  // camera height range above the slab
  double max_height_mm = 800;
  double max_tilt_deg = 25;  // optical axis from the vertical
  double weave_mm = 0;       // > 0: the sweep weaves across the joint, +-weave_mm (four times)
  double side_mm = 0;    // != 0: the camera walks this far to one side of the joint, looking back
  double cell_mm = 0;    // heightfield spacing; 0 picks it from the pixel size
  int extra_stains = 0;  // more stains per scene, for training data with hard negatives
  int threads = 0;       // 0: all cores

  // Throws InputError naming the offending option.
  void Check() const;
};

// Everything needed to render a sweep: the scene, the camera, its poses and per-frame effects.
struct SweepSetup {
  Scene scene;
  CameraIntrinsics intrinsics;
  std::vector<Pose> poses;  // cam_from_world per frame
  std::vector<CameraEffects> effects;
};

// Draws and builds the handheld sweep of `options` (no files written).
[[nodiscard]] SweepSetup MakeSweep(const SynthOptions& options);

// One frame of `jointdq synth --dataset`: its camera, scene and camera effects, before any
// geometry is built or pixel rendered.
struct DatasetSample {
  std::uint64_t sample_seed = 0;
  CameraIntrinsics intrinsics;
  Pose cam_from_world;
  SceneSpec scene;
  CameraEffects effects;
};

// The options.dataset frames that RunSynth renders for these options, in order (no files
// written): the same seed gives the same frames, so a benchmark can re-render a dataset's scenes
// with parts of them changed.
[[nodiscard]] std::vector<DatasetSample> DrawDataset(const SynthOptions& options);

struct SynthSummary {
  int frames_written = 0;
  double damage_area_mm2 = 0;  // sweep mode
  double jdi_percent = 0;
  int spalls = 0;
  double build_seconds = 0;
  double render_seconds = 0;  // rendering only, all frames
};

// Writes the whole output folder (into a temporary sibling, renamed at the end).
SynthSummary RunSynth(const SynthOptions& options);

}  // namespace jointdq::synth
