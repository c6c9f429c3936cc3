// Starting intrinsics of the reconstruction: guessed, or read from a file. The camera model
// itself (core/camera.h) is the renderer's too.
#pragma once

#include <filesystem>
#include <optional>

#include "core/camera.h"

namespace jointdq::reconstruct {

// A guess for a camera with unknown focal length: f = 1.2 x max(width, height) (COLMAP's
// default), principal point at the picture centre, no distortion.
[[nodiscard]] CameraIntrinsics GuessIntrinsics(int width, int height);

// Reads intrinsics from `path`: a 3x3 camera matrix as text (K.txt: nine numbers), or JSON
// with an "intrinsics" object {fx, fy, cx, cy[, k1, k2, width, height]} (scene.json,
// cameras.json) or such an object at the top level. Width and height, when absent, stay 0 and
// are taken from the frames. Throws InputError on anything else.
[[nodiscard]] CameraIntrinsics ReadIntrinsicsFile(const std::filesystem::path& path);

}  // namespace jointdq::reconstruct
