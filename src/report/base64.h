// Base64 (RFC 4648, with padding) for the images and the mesh embedded in report.html.
#pragma once

#include <string>
#include <string_view>

namespace jointdq::report {

[[nodiscard]] std::string Base64Encode(std::string_view bytes);

}  // namespace jointdq::report
