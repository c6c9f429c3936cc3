// Square fiducials from a real dictionary (AprilTag tag36h11 as OpenCV's aruco knows it).
#pragma once

#include <cstdint>
#include <vector>

namespace jointdq::synth {

// The number of markers in the tag36h11 dictionary.
[[nodiscard]] int Tag36h11Count();

// The marker image of tag36h11 `id` as 8 x 8 cells (one black border cell around 6 x 6 data
// bits), row-major from the top-left, 1 = white.
[[nodiscard]] std::vector<std::uint8_t> Tag36h11Bits(int id);

}  // namespace jointdq::synth
