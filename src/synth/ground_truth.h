// Ground truth from a Scene: gt_mesh.ply (the rendered surface inside the mesh box, damaged
// vertices pure red) and the damage statistics computed from exactly that mesh.
#pragma once

#include <cstdint>
#include <vector>

#include "io/colored_mesh.h"
#include "synth/scene.h"

namespace jointdq::synth {

struct SpallTruth {
  double area_mm2 = 0;      // sum of the region's damaged face areas
  double length_mm = 0;     // extent along the joint (x)
  double width_mm = 0;      // extent across the joint (y)
  double max_depth_mm = 0;  // deepest vertex below the slab surface z = 0
};

struct GroundTruth {
  double damage_area_mm2 = 0;  // faces whose three vertices are damage
  double jdi_percent = 0;      // 100 * area / (3 * length * dmax)
  double length_mm = 500;      // L, the observed sawcut length
  double dmax_mm = 25;
  std::vector<SpallTruth> spalls;  // connected damaged regions, largest first
};

struct GroundTruthMesh {
  ColoredMesh mesh;  // mm; damage red (255, 0, 0), nothing else red
  std::vector<std::uint8_t> face_is_damage;
  GroundTruth truth;
};

// The heightfield's triangles inside spec.mesh_box. Vertex positions are rounded to float, as
// the PLY file stores them, before any area is computed, so `jointdq quantify` on the written
// file reproduces truth.damage_area_mm2.
[[nodiscard]] GroundTruthMesh BuildGroundTruthMesh(const Scene& scene);

}  // namespace jointdq::synth
