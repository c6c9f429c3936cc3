// Focal length from a photo's EXIF metadata (exiv2), for image folders without --intrinsics.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "reconstruct/camera_model.h"

namespace jointdq::reconstruct {

struct ExifFocal {
  CameraIntrinsics intrinsics;  // fx = fy from EXIF, principal point at the centre, no distortion
  std::string source;           // which tags gave it, for recon.json
};

// For a `width` x `height` picture: FocalLength (mm) with FocalPlaneXResolution and its
// ResolutionUnit when present (the sensor's pixel pitch), else FocalLengthIn35mmFilm (mm of a
// 36 x 24 mm frame: f_px = f35 x diagonal_px / 43.27). std::nullopt when the file has neither,
// has no EXIF, or cannot be read.
[[nodiscard]] std::optional<ExifFocal> FocalFromExif(const std::filesystem::path& image, int width,
                                                     int height);

}  // namespace jointdq::reconstruct
