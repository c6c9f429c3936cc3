// Which files are pictures: the one list of image extensions that every stage reading frames
// (segment, reconstruct, training data, the pipeline) accepts, compared without case.
#pragma once

#include <filesystem>
#include <string>

namespace jointdq {

// True when `path` ends in .png, .jpg, .jpeg, .tif, .tiff, .bmp or .webp, in any case.
[[nodiscard]] bool IsImageFile(const std::filesystem::path& path);

// The accepted extensions for messages: ".png, .jpg, .jpeg, .tif, .tiff, .bmp, .webp".
[[nodiscard]] const std::string& ImageExtensionsText();

}  // namespace jointdq
