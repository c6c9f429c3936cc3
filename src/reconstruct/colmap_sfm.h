// The COLMAP backend (--sfm colmap): Debian's `colmap` command line (feature_extractor,
// sequential_matcher or exhaustive_matcher, mapper, model_converter) run on the frames, and its
// text model imported as a Reconstruction (OpenCV pixel convention: COLMAP's pixel centres are at
// +0.5, ours at integers).
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "reconstruct/camera_model.h"
#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {

struct ColmapOptions {
  std::string executable = "colmap";
  bool exhaustive = false;  // exhaustive_matcher instead of sequential_matcher
  int overlap = 6;          // sequential_matcher overlap
  int max_image_size = 1280;
  int threads = 2;
  void Check() const;  // throws InputError
};

// Runs COLMAP on `frames` (all in one folder) inside `work_dir` and imports model 0. Given
// intrinsics are passed to COLMAP and held fixed. Frames of several cameras (`cameras`, when
// given) are linked into one folder per camera, which COLMAP gives one camera each
// (ImageReader.single_camera_per_folder). Adds the time per COLMAP step to `seconds`. Throws
// InputError when colmap is missing or fails, or reconstructs nothing.
[[nodiscard]] Reconstruction RunColmapSfm(const std::vector<std::filesystem::path>& frames,
                                          const std::optional<CameraIntrinsics>& intrinsics,
                                          const std::filesystem::path& work_dir,
                                          const ColmapOptions& options,
                                          std::map<std::string, double>* seconds,
                                          const FrameCameras* cameras = nullptr);

// Reads cameras.txt, images.txt and points3D.txt of `model_dir`; images are matched to
// `frames` by file name. Without `cameras`, the frames are one camera (cameras.txt's first);
// with them, each of their cameras takes the COLMAP camera of its registered frames (a camera
// with none keeps the intrinsics given).
[[nodiscard]] Reconstruction ReadColmapTextModel(const std::filesystem::path& model_dir,
                                                 const std::vector<std::filesystem::path>& frames,
                                                 const FrameCameras* cameras = nullptr);

}  // namespace jointdq::reconstruct
