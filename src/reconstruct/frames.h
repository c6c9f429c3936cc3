// Input frames: every image of a folder (sorted by name), or keyframes of a video chosen by
// sharpness.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace jointdq::reconstruct {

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
// paths in video order. Throws InputError when the video cannot be read.
std::vector<std::filesystem::path> ExtractVideoKeyframes(const std::filesystem::path& video,
                                                         const std::filesystem::path& out_dir,
                                                         const VideoKeyframeOptions& options);

}  // namespace jointdq::reconstruct
