// Input frames: every image of a folder (sorted by name), or keyframes of a video chosen by
// sharpness.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace jointdq::reconstruct {

// What jointdq reads from one video (docs/reliability.md, "Resource limits"): frames up to 40
// megapixels (8K UHD is 33) and up to 36000 frames (10 minutes at 60 fps; a joint takes well
// under a minute). A video whose header states more, or that turns out longer while it is read,
// is refused with its figures before any frame is decoded or once the limit is passed.
inline constexpr std::int64_t kMaxVideoFramePixels = 40'000'000;
inline constexpr std::int64_t kMaxVideoFrames = 36'000;

struct VideoKeyframeOptions {
  int max_keyframes = 50;    // the video is cut into this many equal spans...
  int analysis_width = 480;  // ...and the sharpest frame of each (variance of the Laplacian at
                             // this width) is kept
  void Check() const;        // throws InputError
};

// Image files (IsImageFile: .png, .jpg, .jpeg, .tif, .tiff, .bmp, .webp, any case) directly in
// `dir`, sorted by name. Throws InputError when the folder is missing or holds no images.
[[nodiscard]] std::vector<std::filesystem::path> ListImages(const std::filesystem::path& dir);

// Sharpness of a grey picture: variance of its Laplacian.
[[nodiscard]] double Sharpness(const void* cv_mat_gray);

// Reads `video`, writes the chosen keyframes to `out_dir`/NNNN.png (RGB) and returns their
// paths in video order. Throws InputError when the video cannot be read or is over the limits.
std::vector<std::filesystem::path> ExtractVideoKeyframes(const std::filesystem::path& video,
                                                         const std::filesystem::path& out_dir,
                                                         const VideoKeyframeOptions& options);

}  // namespace jointdq::reconstruct
