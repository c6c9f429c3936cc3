#include "reconstruct/exif.h"

#include <exiv2/exiv2.hpp>

#include <fmt/core.h>
#include <cmath>

namespace jointdq::reconstruct {

std::optional<ExifFocal> FocalFromExif(const std::filesystem::path& image, int width, int height) {
  if (width <= 0 || height <= 0) return std::nullopt;
  try {
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);  // odd files give nullopt, not stderr noise
    auto file = Exiv2::ImageFactory::open(image.string());
    if (file.get() == nullptr) return std::nullopt;
    file->readMetadata();
    const Exiv2::ExifData& exif = file->exifData();
    if (exif.empty()) return std::nullopt;
    auto number = [&](const char* key) -> std::optional<double> {
      const auto it = exif.findKey(Exiv2::ExifKey(key));
      if (it == exif.end() || it->count() == 0) return std::nullopt;
      const Exiv2::Rational r = it->toRational(0);
      if (r.second == 0) return std::nullopt;
      const double v = static_cast<double>(r.first) / r.second;
      if (!(v > 0) || !std::isfinite(v)) return std::nullopt;
      return v;
    };
    ExifFocal out;
    out.intrinsics.width = width;
    out.intrinsics.height = height;
    out.intrinsics.cx = (width - 1) / 2.0;
    out.intrinsics.cy = (height - 1) / 2.0;
    double f = 0;
    const auto focal_mm = number("Exif.Photo.FocalLength");
    const auto plane_x = number("Exif.Photo.FocalPlaneXResolution");
    const auto f35 = number("Exif.Photo.FocalLengthIn35mmFilm");
    if (focal_mm && plane_x) {
      // ResolutionUnit 2 = inch (the default), 3 = cm, 4 = mm.
      double per_mm = *plane_x / 25.4;
      const auto unit = exif.findKey(Exiv2::ExifKey("Exif.Photo.FocalPlaneResolutionUnit"));
      if (unit != exif.end() && unit->count() > 0) {
        const long u = unit->toLong(0);
        if (u == 3) per_mm = *plane_x / 10.0;
        if (u == 4) per_mm = *plane_x;
      }
      // The resolution is for the sensor's full width; rescale to this picture's width when
      // the camera wrote PixelXDimension for another size.
      double scale = 1.0;
      if (const auto px = number("Exif.Photo.PixelXDimension"); px && *px > 0) {
        scale = std::max(width, height) / std::max(*px, 1.0);
        if (scale < 0.2 || scale > 5) scale = 1.0;
      }
      f = *focal_mm * per_mm * scale;
      out.source = fmt::format("EXIF FocalLength {:.2f} mm x FocalPlaneXResolution", *focal_mm);
    } else if (f35) {
      f = *f35 * std::hypot(width, height) / std::hypot(36.0, 24.0);
      out.source = fmt::format("EXIF FocalLengthIn35mmFilm {:.0f} mm", *f35);
    }
    if (!(f > 0.1 * std::max(width, height) && f < 20.0 * std::max(width, height))) {
      return std::nullopt;  // absent or implausible
    }
    out.intrinsics.fx = out.intrinsics.fy = f;
    return out;
  } catch (const Exiv2::Error&) {
    return std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace jointdq::reconstruct
