#include "synth/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace jointdq::synth {
namespace {

// sRGB bytes of a linear albedo, kept away from anything the damage rule could call red.
Rgb8 VertexColor(const Rgb& albedo) {
  auto enc = [](float c) {
    c = std::clamp(c, 0.0f, 1.0f);
    const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
    return static_cast<std::uint8_t>(std::lround(s * 255));
  };
  Rgb8 c{enc(albedo.x()), enc(albedo.y()), enc(albedo.z())};
  // Never red: a strong red with weak green and blue is pulled back to brown.
  const int low = std::max(c.g, c.b);
  if (c.r > 150 && low < 80) {
    c.g = std::max<std::uint8_t>(c.g, 80);
    c.b = std::max<std::uint8_t>(c.b, 80);
  }
  return c;
}

int Find(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

}  // namespace

GroundTruthMesh BuildGroundTruthMesh(const Scene& s) {
  const SceneSpec& spec = s.spec;
  const Box2& box = spec.mesh_box;
  auto col = [&](double x) { return static_cast<int>(std::lround((x - s.x0_mm) / s.cell_mm)); };
  auto row = [&](double y) { return static_cast<int>(std::lround((y - s.y0_mm) / s.cell_mm)); };
  const int i0 = std::clamp(col(box.x0), 0, s.nx - 1), i1 = std::clamp(col(box.x1), 0, s.nx - 1);
  const int j0 = std::clamp(row(box.y0), 0, s.ny - 1), j1 = std::clamp(row(box.y1), 0, s.ny - 1);
  const int mx = i1 - i0 + 1, my = j1 - j0 + 1;

  GroundTruthMesh out;
  ColoredMesh& mesh = out.mesh;
  mesh.positions.reserve(static_cast<size_t>(mx) * my);
  mesh.colors.reserve(static_cast<size_t>(mx) * my);
  std::vector<std::uint8_t> damaged;
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const size_t v = s.Index(i, j);
      mesh.positions.emplace_back(static_cast<float>(s.X(i)), static_cast<float>(s.Y(j)),
                                  s.z_mm[v]);
      const bool red = s.label[v] == kLabelDamage;
      damaged.push_back(red ? 1 : 0);
      mesh.colors.push_back(red ? Rgb8{255, 0, 0} : VertexColor(s.albedo[v]));
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>((j - j0) * mx + (i - i0)); };
  for (int j = j0; j < j1; ++j) {
    for (int i = i0; i < i1; ++i) {
      // The renderer's split: (v00, v10, v11) and (v00, v11, v01), counter-clockwise from +z.
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }

  // Damage area and connected regions (faces sharing a vertex), as the quantify stage finds them.
  GroundTruth& truth = out.truth;
  truth.length_mm = spec.observed_length_mm;
  truth.dmax_mm = spec.dmax_mm;
  const size_t nv = mesh.positions.size();
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  out.face_is_damage.assign(mesh.triangles.size(), 0);
  std::vector<double> face_area(mesh.triangles.size(), 0.0);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    if (!(damaged[t[0]] && damaged[t[1]] && damaged[t[2]])) continue;
    out.face_is_damage[f] = 1;
    face_area[f] = TriangleArea(mesh, t);
    truth.damage_area_mm2 += face_area[f];
    const int a = Find(parent, static_cast<int>(t[0]));
    for (int k = 1; k < 3; ++k) {
      const int b = Find(parent, static_cast<int>(t[k]));
      if (a != b) parent[b] = a;
    }
  }
  truth.jdi_percent = 100.0 * truth.damage_area_mm2 / (3.0 * truth.length_mm * truth.dmax_mm);

  struct Region {
    SpallTruth t;
    double x0 = 1e30, x1 = -1e30, y0 = 1e30, y1 = -1e30;
    double min_x = 1e30;
  };
  std::vector<int> region_of(nv, -1);
  std::vector<Region> regions;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (!out.face_is_damage[f]) continue;
    const Triangle& t = mesh.triangles[f];
    const int root = Find(parent, static_cast<int>(t[0]));
    if (region_of[root] < 0) {
      region_of[root] = static_cast<int>(regions.size());
      regions.emplace_back();
    }
    Region& r = regions[region_of[root]];
    r.t.area_mm2 += face_area[f];
    for (std::uint32_t v : t) {
      const Eigen::Vector3d& p = mesh.positions[v];
      r.x0 = std::min(r.x0, p.x());
      r.x1 = std::max(r.x1, p.x());
      r.y0 = std::min(r.y0, p.y());
      r.y1 = std::max(r.y1, p.y());
      r.t.max_depth_mm = std::max(r.t.max_depth_mm, -p.z());
    }
  }
  std::stable_sort(regions.begin(), regions.end(), [](const Region& a, const Region& b) {
    if (a.t.area_mm2 != b.t.area_mm2) return a.t.area_mm2 > b.t.area_mm2;
    return a.x0 < b.x0;
  });
  for (Region& r : regions) {
    r.t.length_mm = r.x1 - r.x0;
    r.t.width_mm = r.y1 - r.y0;
    truth.spalls.push_back(r.t);
  }
  return out;
}

}  // namespace jointdq::synth
