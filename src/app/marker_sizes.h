// --marker-size ID:MM arguments, shared by `reconstruct` and `run`.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace jointdq::app {

// Parses "ID:MM" strings; throws InputError naming the first malformed one.
[[nodiscard]] std::map<int, double> ParseMarkerSizes(const std::vector<std::string>& args);

}  // namespace jointdq::app
