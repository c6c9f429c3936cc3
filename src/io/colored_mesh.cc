#include "io/colored_mesh.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "core/error.h"

namespace jointdq {

void ValidateMesh(const ColoredMesh& mesh, const std::filesystem::path& source) {
  if (mesh.triangles.empty()) throw FileError(source, "the mesh has no faces");
  if (mesh.colors.size() != mesh.positions.size()) {
    throw FileError(source, "the mesh has no vertex colours (red, green, blue)");
  }
  if (!mesh.damage.empty() && mesh.damage.size() != mesh.positions.size()) {
    throw FileError(source, "the 'damage' property does not have one value per vertex");
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!mesh.positions[i].allFinite()) {
      throw FileError(
          source, "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or infinity)");
    }
  }
  const size_t n = mesh.positions.size();
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (std::uint32_t v : mesh.triangles[f]) {
      if (v >= n) {
        throw FileError(source, "face " + std::to_string(f) + " refers to vertex " +
                                    std::to_string(v) + " but there are only " + std::to_string(n) +
                                    " vertices");
      }
    }
  }
}

double TriangleArea(const ColoredMesh& mesh, const Triangle& t) {
  const Eigen::Vector3d& a = mesh.positions[t[0]];
  const Eigen::Vector3d& b = mesh.positions[t[1]];
  const Eigen::Vector3d& c = mesh.positions[t[2]];
  return 0.5 * (b - a).cross(c - a).norm();
}

}  // namespace jointdq
