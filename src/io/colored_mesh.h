// The triangle mesh every stage exchanges: positions, per-vertex RGB colour, optional per-vertex
// damage probability. Positions are in the units of the file they came from; the quantify stage
// converts to millimetres with an explicit scale.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace jointdq {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

using Triangle = std::array<std::uint32_t, 3>;

struct ColoredMesh {
  std::vector<Eigen::Vector3d> positions;  // one per vertex, in file units
  std::vector<Rgb8> colors;                // one per vertex (RGB, not BGR)
  std::vector<float> damage;               // empty, or one per vertex in [0, 1]
  std::vector<Triangle> triangles;         // counter-clockwise vertex indices

  [[nodiscard]] size_t num_vertices() const { return positions.size(); }
  [[nodiscard]] size_t num_triangles() const { return triangles.size(); }
};

// Checks what every consumer relies on and throws InputError naming `source` otherwise:
// at least one triangle, one colour per vertex, damage empty or one per vertex, every index in
// range, and every coordinate finite.
void ValidateMesh(const ColoredMesh& mesh, const std::filesystem::path& source);

// Area of one triangle, in squared position units.
[[nodiscard]] double TriangleArea(const ColoredMesh& mesh, const Triangle& t);

}  // namespace jointdq
