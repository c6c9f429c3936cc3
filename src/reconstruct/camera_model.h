// Starting intrinsics of the reconstruction: guessed, or read from a file. The camera model
// itself (core/camera.h) is the renderer's too.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "core/camera.h"

namespace jointdq::reconstruct {

// The cameras of one reconstruction: one set of intrinsics per physical camera (a phone, one
// lens of it at one zoom) and which of them took each frame. A video, or a folder of one phone's
// photos, has one camera; a folder mixing phones or lenses has one per distinct sensor size and
// EXIF focal length (docs/reconstruct.md, "Frames from more than one camera").
struct FrameCameras {
  std::vector<CameraIntrinsics> cameras;  // full resolution
  std::vector<int> camera_of_frame;       // per frame, an index into `cameras`

  // `frames` frames of the one camera `k`.
  [[nodiscard]] static FrameCameras One(const CameraIntrinsics& k, int frames);
  [[nodiscard]] const CameraIntrinsics& ForFrame(int frame) const {
    return cameras[static_cast<size_t>(camera_of_frame[static_cast<size_t>(frame)])];
  }
  [[nodiscard]] int NumFrames() const { return static_cast<int>(camera_of_frame.size()); }
  [[nodiscard]] int NumCameras() const { return static_cast<int>(cameras.size()); }
  // Whether frames a and b were taken by the same camera.
  [[nodiscard]] bool Shared(int a, int b) const {
    return camera_of_frame[static_cast<size_t>(a)] == camera_of_frame[static_cast<size_t>(b)];
  }
  // Every frame names a camera, and every camera is used and valid.
  [[nodiscard]] bool Valid() const;
};

// The pixel at which the distortion-free camera `to` (its fx, fy, cx, cy) sees the ray of pixel
// `uv` of camera `from`; from.Undistort(uv) when `to` is `from`. One essential matrix with `to`'s
// camera matrix then relates the frames of two cameras.
[[nodiscard]] Eigen::Vector2d UndistortInto(const CameraIntrinsics& from,
                                            const CameraIntrinsics& to, const Eigen::Vector2d& uv);

// The guessed focal length over the picture's longer side. A phone's main camera is about a
// 26 mm lens in 35 mm terms: 0.72 x the width of a 16:9 video, up to about 0.85 x where the
// video's stabilisation crops the sensor. COLMAP's 1.2, a 43 mm lens, is a longer lens than
// phones film with; from it one synthetic joint settled in a bent model (docs/reconstruct.md).
inline constexpr double kGuessedFocalPerSide = 0.85;

// A guess for a camera with unknown focal length: f = kGuessedFocalPerSide x max(width,
// height), principal point at the picture centre, no distortion.
[[nodiscard]] CameraIntrinsics GuessIntrinsics(int width, int height);

// Reads intrinsics from `path`: a 3x3 camera matrix as text (K.txt: nine numbers), or JSON
// with an "intrinsics" object {fx, fy, cx, cy[, k1, k2, width, height]} (scene.json,
// cameras.json) or such an object at the top level. Width and height, when absent, stay 0 and
// are taken from the frames. Throws InputError on anything else.
[[nodiscard]] CameraIntrinsics ReadIntrinsicsFile(const std::filesystem::path& path);

}  // namespace jointdq::reconstruct
