// Frames held either way up: one camera, one orientation.
//
// A phone stores a photo's pixels as its sensor saw them and says in the EXIF Orientation tag
// (1-8) how to turn them for display; a portrait video likewise carries a rotation. Structure
// from motion needs every frame of one camera in one orientation, so that one focal length and
// one distortion serve them all. OrientFrames brings the frames of a folder to one orientation
// (docs/reconstruct.md, "Frames held either way up"):
//   - frames whose stored pixels have the camera's size are, when they all carry one EXIF
//     orientation, turned as it says (shown as a viewer shows them); when they carry several
//     (the phone held either way), they are all used as stored: the sensor's own orientation,
//     the same picture of the sensor whichever way the phone was held;
//   - frames stored at the transposed size (pixels already turned by software) are first turned
//     back by their own EXIF orientation, then as the others.
// Every later step (segmentation, structure from motion, the dense surface, the report's
// pictures) reads the oriented frames, so damage lands where it was seen.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io/pixel_turn.h"
#include "reconstruct/camera_model.h"

namespace jointdq::reconstruct {

// The EXIF Orientation tag of an image file: 1-8, or 0 when it has none or no readable EXIF.
// Throws InputError naming the file for a value outside 1-8.
[[nodiscard]] int ReadExifOrientation(const std::filesystem::path& image);

// How one frame was brought to the orientation jointdq works in.
struct FrameOrientation {
  std::filesystem::path source;             // the input picture (or video)
  int stored_width = 0, stored_height = 0;  // its pixels as stored
  int exif_orientation = 0;                 // 1-8; 0: none (videos: none)
  int video_rotation_deg = 0;               // a video's rotation metadata (clockwise)
  PixelTurn turn;          // applied to the stored pixels to give the frame jointdq works on
  bool rewritten = false;  // written turned to the frames folder instead of being read in place
};

struct OrientedFrames {
  std::vector<std::filesystem::path> frames;  // what the later steps read, in input order
  std::vector<FrameOrientation> orientation;  // one per frame
  // Which camera took each frame (0, 1, ... in the order of their first frames): one per
  // distinct sensor size and EXIF focal length; empty means camera 0 for every frame.
  std::vector<int> camera_of_frame;
  // Per camera, what tells it apart for messages ("Apple iPhone 7, 3.99 mm, 4032x3024").
  std::vector<std::string> camera_labels;
  // The turn from the first camera's pixels as it stores them (its sensor) to the frames: given
  // intrinsics of the transposed size are turned by it (TurnedIntrinsics).
  PixelTurn sensor_turn;

  [[nodiscard]] int NumCameras() const {
    return camera_labels.empty() ? 1 : static_cast<int>(camera_labels.size());
  }
  [[nodiscard]] int CameraOf(size_t frame) const {
    return camera_of_frame.empty() ? 0 : camera_of_frame.at(frame);
  }
};

// The intrinsics of `k`'s camera for its pictures turned by `turn` (fx and fy swapped by a
// quarter turn, the principal point moved with the pixels; k1, k2 are radial and unchanged).
// Needs k.width and k.height.
[[nodiscard]] CameraIntrinsics TurnedIntrinsics(const CameraIntrinsics& k, const PixelTurn& turn);

// Plans the orientation of `images` (a folder's pictures, in name order) and, when any frame
// must be turned otherwise than a reader honouring EXIF would show it, writes every frame
// turned to `out_dir`/<stem>.png (created if missing; each file atomically) and returns those.
// Otherwise the frames are the input files, read in place. The frames are first told apart by
// camera: one per sensor size (either way up) and EXIF focal length; a frame without an EXIF
// focal length belongs to the largest camera of its size. Each camera is oriented on its own.
// Throws InputError naming the file for an EXIF orientation outside 1-8, for a frame without
// an EXIF focal length whose size no other frame has (a camera of one frame that nothing can
// calibrate), and for a transposed frame no EXIF orientation says how to turn.
[[nodiscard]] OrientedFrames OrientFrames(const std::vector<std::filesystem::path>& images,
                                          const std::filesystem::path& out_dir, int threads = 2);

// The records of a video's keyframes `frames` (written by ExtractVideoKeyframes): the video's
// decoder already turned every frame upright by its rotation metadata, the same for all.
[[nodiscard]] OrientedFrames VideoOrientedFrames(const std::filesystem::path& video,
                                                 std::vector<std::filesystem::path> frames);

}  // namespace jointdq::reconstruct
