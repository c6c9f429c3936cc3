// The top view of the joint (the paper's Fig. 10): the mesh seen from above, damaged faces in
// green.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "io/colored_mesh.h"

namespace jointdq::report {

// The longest side of a top view, in pixels; px_per_mm is lowered to fit.
inline constexpr int kTopViewMaxPixels = 4000;

// Orthographic rasterisation looking down -z of a mesh in the joint frame (x along the joint,
// y across it, z up, slab surface z = 0, millimetres). Each face is filled with the mean colour
// of its three vertices, or green (0, 255, 0) where face_is_damage[face] != 0; a z-buffer keeps
// the highest face. Image column = x, row = -y (north up), `px_per_mm` pixels per millimetre
// (lowered so the long side stays within kTopViewMaxPixels), white background and margin, and
// a millimetre scale bar under the mesh. `face_is_damage` is empty (no damage) or has one
// entry per face. With a finite measured window [window_x_from_mm, window_x_to_mm] along x
// (QuantifyOptions' window), the mesh outside it is dimmed and the window's ends are drawn as
// dark lines. Returns an 8-bit BGR image (OpenCV's order, ready for cv::imwrite).
// Throws InputError on an invalid mesh, a wrong face_is_damage size or px_per_mm <= 0.
[[nodiscard]] cv::Mat RenderTopView(
    const ColoredMesh& mesh_mm, const std::vector<std::uint8_t>& face_is_damage, double px_per_mm,
    double window_x_from_mm = -std::numeric_limits<double>::infinity(),
    double window_x_to_mm = std::numeric_limits<double>::infinity());

// PNG bytes of an 8-bit image (BGR or grey), for report.html and files.
[[nodiscard]] std::string EncodePng(const cv::Mat& image);

}  // namespace jointdq::report
