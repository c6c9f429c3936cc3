// Meshes whose damage area is known exactly, for tests and benchmarks.
#pragma once

#include <Eigen/Geometry>
#include <functional>

#include "io/colored_mesh.h"

namespace jointdq::testing {

inline constexpr Rgb8 kDamageRed{255, 0, 0};
inline constexpr Rgb8 kConcreteGrey{150, 150, 145};
inline constexpr Rgb8 kBrightGrey{245, 245, 245};  // bright concrete: R > 230 but not red

// A flat grid in the z = 0 plane: (nx + 1) x (ny + 1) vertices at `spacing` from `origin`,
// 2 * nx * ny triangles. `color(x, y)` colours each vertex.
[[nodiscard]] ColoredMesh MakeGrid(int nx, int ny, double spacing, Eigen::Vector2d origin,
                                   const std::function<Rgb8(double x, double y)>& color);

// Colour function: `inside` within the axis-aligned rectangle [x0, x1] x [y0, y1] (inclusive),
// `outside` elsewhere. With grid-aligned corners, the all-red faces cover exactly the rectangle.
[[nodiscard]] std::function<Rgb8(double, double)> Rectangle(double x0, double x1, double y0,
                                                            double y1, Rgb8 inside,
                                                            Rgb8 outside = kConcreteGrey);

// Applies a rigid or similarity transform to every vertex.
void Transform(ColoredMesh& mesh, const Eigen::Affine3d& transform);

// Appends `other` to `mesh` (no vertices are shared).
void Append(ColoredMesh& mesh, const ColoredMesh& other);

// The sample joint that ships in data/sample/: two slabs, a 6 mm sawcut groove with vertical
// walls, two red-masked spalls as a reconstruction would colour them, and bright grey patches.
[[nodiscard]] ColoredMesh MakeSampleJointMesh();

}  // namespace jointdq::testing
