#include "quantify/damage_regions.h"

#include <algorithm>
#include <array>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace jointdq {
namespace {

struct PositionHash {
  size_t operator()(const Eigen::Vector3d& p) const {
    size_t h = 0;
    for (int i = 0; i < 3; ++i) {
      const double v = p[i] == 0.0 ? 0.0 : p[i];  // -0 and +0 are the same position
      h ^= std::hash<double>{}(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    return h;
  }
};

class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  size_t Find(size_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void Union(size_t a, size_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<size_t> parent_;
};

}  // namespace

std::vector<DamageRegion> FindDamageRegions(const ColoredMesh& mesh,
                                            const std::vector<std::uint8_t>& face_is_damage,
                                            const std::vector<double>& face_area_mm2,
                                            double scale_to_mm) {
  // Weld the vertices of damaged faces by position: welded id per used vertex.
  std::unordered_map<Eigen::Vector3d, size_t, PositionHash> id_of_position;
  std::unordered_map<std::uint32_t, size_t> id_of_vertex;
  auto welded_id = [&](std::uint32_t v) {
    auto it = id_of_vertex.find(v);
    if (it != id_of_vertex.end()) return it->second;
    auto [pit, inserted] = id_of_position.try_emplace(mesh.positions[v], id_of_position.size());
    id_of_vertex.emplace(v, pit->second);
    return pit->second;
  };
  std::vector<size_t> damaged_faces;
  std::vector<std::array<size_t, 3>> face_ids;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (!face_is_damage[f]) continue;
    damaged_faces.push_back(f);
    const Triangle& t = mesh.triangles[f];
    face_ids.push_back({welded_id(t[0]), welded_id(t[1]), welded_id(t[2])});
  }
  DisjointSets sets(id_of_position.size());
  for (const auto& ids : face_ids) {
    sets.Union(ids[0], ids[1]);
    sets.Union(ids[0], ids[2]);
  }
  std::unordered_map<size_t, size_t> region_of_root;
  std::vector<DamageRegion> regions;
  for (size_t k = 0; k < damaged_faces.size(); ++k) {
    const size_t root = sets.Find(face_ids[k][0]);
    auto [it, inserted] = region_of_root.try_emplace(root, regions.size());
    if (inserted) {
      DamageRegion r;
      r.bbox_min_mm = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      r.bbox_max_mm = -r.bbox_min_mm;
      regions.push_back(r);
    }
    DamageRegion& region = regions[it->second];
    const size_t f = damaged_faces[k];
    region.area_mm2 += face_area_mm2[f];
    ++region.num_faces;
    for (std::uint32_t v : mesh.triangles[f]) {
      const Eigen::Vector3d p = mesh.positions[v] * scale_to_mm;
      region.bbox_min_mm = region.bbox_min_mm.cwiseMin(p);
      region.bbox_max_mm = region.bbox_max_mm.cwiseMax(p);
    }
  }
  std::stable_sort(regions.begin(), regions.end(),
                   [](const DamageRegion& a, const DamageRegion& b) { return a.area_mm2 > b.area_mm2; });
  return regions;
}

}  // namespace jointdq
