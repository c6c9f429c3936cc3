// The printed sizes of the scale markers, one per AprilTag id, written ID:MM: the --marker-size
// arguments of `reconstruct` and `run`, and the marker_sizes column of a batch manifest.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace jointdq::reconstruct {

// Parses "ID:MM" strings; throws InputError naming the first malformed one after `source`
// (e.g. "--marker-size").
[[nodiscard]] std::map<int, double> ParseMarkerSizes(const std::vector<std::string>& args,
                                                     const std::string& source = "--marker-size");

}  // namespace jointdq::reconstruct
