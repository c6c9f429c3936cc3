// A CPU ray caster for a Scene's heightfield: perspective with radial distortion, exact
// occlusion, and a label buffer that marks where damaged triangles are seen.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/camera.h"
#include "synth/scene.h"

namespace jointdq::synth {

struct RenderedFrame {
  int width = 0, height = 0;
  std::vector<float> rgb;          // linear radiance, 3 per pixel, row-major
  std::vector<std::uint8_t> mask;  // 255 where a damaged triangle is the first hit, else 0
};

// The heightfield triangle a ray hits first.
struct RayHit {
  bool in_domain = false;  // false: the ray met the flat slab outside the heightfield
  double t = 0;            // along the (unnormalised) direction
  int i = 0, j = 0;        // cell
  bool upper = false;      // triangle (v00, v11, v01) rather than (v00, v10, v11)
  float fx = 0, fy = 0;    // position inside the cell, 0..1
};

// Casts one ray (origin and direction in world mm, direction.z < 0).
[[nodiscard]] RayHit CastRay(const Scene& scene, const Eigen::Vector3d& origin,
                             const Eigen::Vector3d& direction);

// True when the hit triangle's three vertices are damage.
[[nodiscard]] bool HitIsDamage(const Scene& scene, const RayHit& hit);

// Renders one frame (parallel over rows; the result does not depend on the thread count).
[[nodiscard]] RenderedFrame Render(const Scene& scene, const CameraIntrinsics& intrinsics,
                                   const Pose& cam_from_world);

}  // namespace jointdq::synth
