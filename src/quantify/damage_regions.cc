#include "quantify/damage_regions.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Geometry>

#include "quantify/disjoint_sets.h"

namespace jointdq::quantify {
namespace {

bool PositionLess(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (a.x() != b.x()) return a.x() < b.x();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.z() < b.z();
}

}  // namespace

std::vector<DamageRegion> FindDamageRegions(const ColoredMesh& mesh,
                                            const std::vector<std::uint8_t>& face_is_damage,
                                            const std::vector<double>& face_area_mm2,
                                            double scale_to_mm) {
  const size_t n = mesh.positions.size();
  DisjointSets sets(n);
  std::vector<std::uint8_t> used(n, 0);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (!face_is_damage[f]) continue;
    const Triangle& t = mesh.triangles[f];
    sets.Union(t[0], t[1]);
    sets.Union(t[0], t[2]);
    used[t[0]] = used[t[1]] = used[t[2]] = 1;
  }
  // Vertices at the same position are one vertex: sort the used ones by position and join runs.
  std::vector<std::uint32_t> by_position;
  for (size_t v = 0; v < n; ++v) {
    if (used[v]) by_position.push_back(static_cast<std::uint32_t>(v));
  }
  std::sort(by_position.begin(), by_position.end(), [&](std::uint32_t a, std::uint32_t b) {
    return PositionLess(mesh.positions[a], mesh.positions[b]);
  });
  for (size_t i = 1; i < by_position.size(); ++i) {
    if (mesh.positions[by_position[i]] == mesh.positions[by_position[i - 1]]) {
      sets.Union(by_position[i], by_position[i - 1]);
    }
  }

  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> region_of_root(n, kNone);
  std::vector<DamageRegion> regions;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (!face_is_damage[f]) continue;
    const Triangle& t = mesh.triangles[f];
    const std::uint32_t root = sets.Find(t[0]);
    if (region_of_root[root] == kNone) {
      region_of_root[root] = static_cast<std::uint32_t>(regions.size());
      DamageRegion r;
      r.bbox_min_mm = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      r.bbox_max_mm = -r.bbox_min_mm;
      regions.push_back(r);
    }
    DamageRegion& region = regions[region_of_root[root]];
    region.area_mm2 += face_area_mm2[f];
    const Eigen::Vector3d a = mesh.positions[t[1]] - mesh.positions[t[0]];
    const Eigen::Vector3d b = mesh.positions[t[2]] - mesh.positions[t[0]];
    region.planimetric_area_mm2 += 0.5 * std::abs(a.cross(b).z()) * scale_to_mm * scale_to_mm;
    ++region.num_faces;
    region.faces.push_back(static_cast<std::uint32_t>(f));
    for (std::uint32_t v : t) {
      const Eigen::Vector3d p = mesh.positions[v] * scale_to_mm;
      region.bbox_min_mm = region.bbox_min_mm.cwiseMin(p);
      region.bbox_max_mm = region.bbox_max_mm.cwiseMax(p);
    }
  }
  std::stable_sort(
      regions.begin(), regions.end(),
      [](const DamageRegion& a, const DamageRegion& b) { return a.area_mm2 > b.area_mm2; });
  return regions;
}

}  // namespace jointdq::quantify
