#include "synth/scene.h"

#include <algorithm>
#include <cmath>

namespace jointdq::synth {

std::string_view SurfaceName(Surface s) {
  switch (s) {
    case Surface::kSidewalk:
      return "sidewalk";
    case Surface::kParking:
      return "parking";
    case Surface::kJpcp:
      return "jpcp";
  }
  return "sidewalk";
}

std::optional<Surface> ParseSurface(std::string_view name) {
  if (name == "sidewalk") return Surface::kSidewalk;
  if (name == "parking") return Surface::kParking;
  if (name == "jpcp") return Surface::kJpcp;
  return std::nullopt;
}

std::array<Eigen::Vector3d, 4> MarkerSpec::CornersWorld() const {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  // Marker image: u right, v down. On the slab, u runs along (c, s) and v along (s, -c), so a
  // camera looking down with image x along world x sees the marker upright.
  auto world = [&](double u, double v) {
    const double a = (u - 0.5) * size_mm, b = (v - 0.5) * size_mm;
    return Eigen::Vector3d(center_mm.x() + a * c + b * s, center_mm.y() + a * s - b * c, 0.0);
  };
  return {world(0, 0), world(1, 0), world(1, 1), world(0, 1)};
}

Eigen::Vector2d MarkerSpec::ToMarker(double x_mm, double y_mm) const {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const double dx = x_mm - center_mm.x(), dy = y_mm - center_mm.y();
  const double a = dx * c + dy * s;  // along u
  const double b = dx * s - dy * c;  // along v
  return {a / size_mm + 0.5, b / size_mm + 0.5};
}

Scene BuildScene(const SceneSpec& spec) {
  Scene scene;
  scene.spec = spec;
  scene.cell_mm = spec.cell_mm;
  scene.x0_mm = spec.domain.x0;
  scene.y0_mm = spec.domain.y0;
  scene.nx = std::max(2, static_cast<int>(std::ceil(spec.domain.width() / spec.cell_mm)) + 1);
  scene.ny = std::max(2, static_cast<int>(std::ceil(spec.domain.height() / spec.cell_mm)) + 1);
  BuildGeometry(scene);
  BuildAlbedo(scene);
  BuildLighting(scene);
  return scene;
}

}  // namespace jointdq::synth
