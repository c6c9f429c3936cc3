// Connected damaged regions (spalls, ravelled stretches) of a mesh.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "io/colored_mesh.h"

namespace jointdq::quantify {

struct DamageRegion {
  double area_mm2 = 0.0;  // sum of the region's face areas
  // The same faces projected on the mesh's x-y plane (the slab plane of an aligned mesh).
  double planimetric_area_mm2 = 0.0;
  size_t num_faces = 0;
  Eigen::Vector3d bbox_min_mm = Eigen::Vector3d::Zero();  // axis-aligned box, mesh frame, mm
  Eigen::Vector3d bbox_max_mm = Eigen::Vector3d::Zero();
  std::vector<std::uint32_t> faces;  // the region's face indices, ascending
};

// Groups the faces with face_is_damage[f] != 0 into regions that share a vertex. Vertices at the
// same position are one vertex, so meshes whose faces were split (per-face UVs) still connect.
// `face_area_mm2` holds every face's area; `scale_to_mm` converts positions to mm.
// Regions are sorted by decreasing area.
[[nodiscard]] std::vector<DamageRegion> FindDamageRegions(
    const ColoredMesh& mesh, const std::vector<std::uint8_t>& face_is_damage,
    const std::vector<double>& face_area_mm2, double scale_to_mm);

}  // namespace jointdq::quantify
