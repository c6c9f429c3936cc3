#include "io/image_files.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>

namespace jointdq {
namespace {

// All of them read by OpenCV's imgcodecs as Debian builds it.
constexpr std::array<std::string_view, 7> kExtensions = {".png",  ".jpg", ".jpeg", ".tif",
                                                         ".tiff", ".bmp", ".webp"};

}  // namespace

bool IsImageFile(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end();
}

const std::string& ImageExtensionsText() {
  static const std::string text = [] {
    std::string s;
    for (const std::string_view e : kExtensions) {
      if (!s.empty()) s += ", ";
      s += e;
    }
    return s;
  }();
  return text;
}

}  // namespace jointdq
