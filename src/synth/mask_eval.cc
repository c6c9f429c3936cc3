#include "synth/mask_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace jointdq::synth {

std::vector<std::uint8_t> ProjectDamageMask(const ColoredMesh& mesh,
                                            std::span<const std::uint8_t> face_is_damage,
                                            const CameraIntrinsics& k, const Pose& cam_from_world) {
  const int w = k.width, h = k.height;
  std::vector<float> depth(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  std::vector<std::uint8_t> mask(static_cast<size_t>(w) * h, 0);
  // Project every vertex once.
  std::vector<Eigen::Vector3d> uvz(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Eigen::Vector3d p = cam_from_world * mesh.positions[v];
    if (p.z() <= 1e-6) {
      uvz[v] = Eigen::Vector3d(0, 0, -1);
      continue;
    }
    const Eigen::Vector2d uv = k.Project(p);
    uvz[v] = Eigen::Vector3d(uv.x(), uv.y(), p.z());
  }
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Eigen::Vector3d &a = uvz[t[0]], &b = uvz[t[1]], &c = uvz[t[2]];
    if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (area == 0) continue;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int u1 = std::min(w - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int v1 = std::min(h - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    const std::uint8_t value = face_is_damage[f] ? 255 : 0;
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        // Barycentric coordinates of the pixel centre; both windings are accepted.
        const double w0 = ((b.x() - u) * (c.y() - v) - (b.y() - v) * (c.x() - u)) / area;
        const double w1 = ((c.x() - u) * (a.y() - v) - (c.y() - v) * (a.x() - u)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // Perspective-correct depth: interpolate 1/z.
        const double inv_z = w0 / a.z() + w1 / b.z() + w2 / c.z();
        const float z = static_cast<float>(1.0 / inv_z);
        const size_t px = static_cast<size_t>(v) * w + u;
        if (z < depth[px]) {
          depth[px] = z;
          mask[px] = value;
        }
      }
    }
  }
  return mask;
}

double MaskIoU(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  size_t inter = 0, uni = 0;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    const bool x = a[i] != 0, y = b[i] != 0;
    inter += x && y;
    uni += x || y;
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

}  // namespace jointdq::synth
