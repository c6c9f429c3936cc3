// The size a picture states in its header, read before any pixel is decoded, and the limit
// jointdq holds every picture to, so a file that claims 100000 x 100000 pixels is refused
// before anything is allocated (docs/reliability.md, "Resource limits").
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <optional>

namespace jointdq {

// The most pixels jointdq decodes from one picture: 250 megapixels (a 200-megapixel phone photo
// fits; one such frame takes 750 MB decoded).
inline constexpr std::int64_t kMaxImagePixels = 250'000'000;

struct ImageHeaderSize {
  std::int64_t width = 0, height = 0;
};

// Width and height as a PNG, JPEG, BMP, WebP or TIFF header states them; std::nullopt when the
// stream holds none of these or its header is cut short. Reads only the header (for JPEG, the
// markers up to the frame header).
[[nodiscard]] std::optional<ImageHeaderSize> ReadImageHeaderSize(std::istream& in);

// Throws InputError naming the file when its header states more than kMaxImagePixels pixels or
// a zero side. A file whose header cannot be read is left to the decoder (which reports it).
void CheckImageSize(const std::filesystem::path& path);

}  // namespace jointdq
