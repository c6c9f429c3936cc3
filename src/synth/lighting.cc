// Irradiance per heightfield vertex: direct sun with cast shadows (ray marching towards the sun),
// sky light with ambient occlusion from the local relief, and shadows of off-picture objects.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "synth/features.h"
#include "synth/scene.h"

namespace jointdq::synth {
namespace {

inline float Smoothstepf(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

float HeightAt(const Scene& scene, double x, double y) {
  const double u = (x - scene.x0_mm) / scene.cell_mm, v = (y - scene.y0_mm) / scene.cell_mm;
  if (u < 0 || v < 0 || u >= scene.nx - 1 || v >= scene.ny - 1) return 0.0f;
  const int i = static_cast<int>(u), j = static_cast<int>(v);
  const float fu = static_cast<float>(u - i), fv = static_cast<float>(v - j);
  const float* row0 = &scene.z_mm[scene.Index(i, j)];
  const float* row1 = row0 + scene.nx;
  return (row0[0] * (1 - fu) + row0[1] * fu) * (1 - fv) + (row1[0] * (1 - fu) + row1[1] * fu) * fv;
}

float TileMaxAt(const Scene& scene, double x, double y) {
  const double u = (x - scene.x0_mm) / scene.cell_mm, v = (y - scene.y0_mm) / scene.cell_mm;
  if (u < 0 || v < 0 || u >= scene.nx - 1 || v >= scene.ny - 1) return 0.0f;
  const int ti = static_cast<int>(u) / Scene::kTile, tj = static_cast<int>(v) / Scene::kTile;
  return scene.tile_max_mm[static_cast<size_t>(tj) * scene.ntx + ti];
}

// Soft visibility of the sun from a point: 1 lit, 0 in shadow.
float SunVisibility(const Scene& scene, double x, double y, double z, const Eigen::Vector3d& sun,
                    double softness) {
  const double horizontal = std::hypot(sun.x(), sun.y());
  if (horizontal < 1e-6) return 1.0f;
  const double dx = sun.x() / horizontal, dy = sun.y() / horizontal;
  const double rise = sun.z() / horizontal;  // mm up per mm along
  const double step = scene.cell_mm;
  const double tile_mm = Scene::kTile * scene.cell_mm;
  float vis = 1.0f;
  double s = step;
  while (true) {
    const double rz = z + 0.05 + s * rise;
    if (rz > scene.z_max_mm) break;
    const double px = x + s * dx, py = y + s * dy;
    if (rz > TileMaxAt(scene, px, py) + 0.01) {
      s += std::max(step, 0.5 * tile_mm);
      continue;
    }
    const double clearance = rz - HeightAt(scene, px, py);
    // Penumbra grows with distance to the occluder (the sun's disc plus sky scatter).
    const double width = softness * (0.3 + 0.02 * s);
    vis = std::min(vis, std::clamp(static_cast<float>(0.5 + clearance / width), 0.0f, 1.0f));
    if (vis <= 0.0f) break;
    s += step;
  }
  return vis;
}

}  // namespace

void BuildLighting(Scene& scene) {
  const SceneSpec& spec = scene.spec;
  const Lighting& light = spec.lighting;
  const int nx = scene.nx, ny = scene.ny;
  const double cell = scene.cell_mm;
  // Ambient occlusion from cavities at three scales: how far a vertex lies below its
  // neighbourhood's mean height.
  cv::Mat z(ny, nx, CV_32F, scene.z_mm.data());
  auto blurred = [&](double radius_mm) {
    const int k = std::max(3, static_cast<int>(std::lround(2 * radius_mm / cell)) | 1);
    cv::Mat out;
    cv::blur(z, out, cv::Size(k, k), cv::Point(-1, -1), cv::BORDER_REFLECT);
    return out;
  };
  const cv::Mat b1 = blurred(1.5), b2 = blurred(6), b3 = blurred(25);
  const FeatureIndex index(spec);
  scene.lit.assign(scene.z_mm.size(), Rgb::Zero());
  scene.sun_visibility.assign(scene.z_mm.size(), 0);
  const bool sunny = light.sun_irradiance.maxCoeff() > 0;
#pragma omp parallel
  {
    std::vector<FeatureIndex::BlobHit> blobs;
#pragma omp for schedule(dynamic, 16)
    for (int j = 0; j < ny; ++j) {
      const double y = scene.Y(j);
      for (int i = 0; i < nx; ++i) {
        const double x = scene.X(i);
        const size_t v = scene.Index(i, j);
        const float zc = scene.z_mm[v];
        const float zl = scene.z_mm[scene.Index(std::max(0, i - 1), j)];
        const float zr = scene.z_mm[scene.Index(std::min(nx - 1, i + 1), j)];
        const float zd = scene.z_mm[scene.Index(i, std::max(0, j - 1))];
        const float zu = scene.z_mm[scene.Index(i, std::min(ny - 1, j + 1))];
        Eigen::Vector3d n(-(zr - zl) / (2 * cell), -(zu - zd) / (2 * cell), 1.0);
        n.normalize();
        const float c1 = std::max(0.0f, b1.at<float>(j, i) - zc);
        const float c2 = std::max(0.0f, b2.at<float>(j, i) - zc);
        const float c3 = std::max(0.0f, b3.at<float>(j, i) - zc);
        const float ao = std::exp(-(c1 / 2.5f + c2 / 5.0f + c3 / 14.0f));
        float vis = 0.0f;
        if (sunny) {
          vis = n.dot(light.sun_direction) > 0
                    ? SunVisibility(scene, x, y, zc, light.sun_direction, light.shadow_softness_mm)
                    : 0.0f;
          index.Blobs(x, y, 1.3, blobs);
          for (const auto& h : blobs) {
            if (h.blob->kind != Blob::Kind::kShadow) continue;
            vis *= 1 - h.blob->strength * Smoothstepf(1.25f, 0.8f, static_cast<float>(h.r));
          }
        }
        const float direct = static_cast<float>(std::max(0.0, n.dot(light.sun_direction))) * vis;
        const float sky = ao * static_cast<float>(0.55 + 0.45 * n.z());
        const Rgb irradiance = light.sun_irradiance * direct + light.sky_irradiance * sky +
                               Rgb::Constant(0.04f * ao);  // bounce from the surroundings
        scene.lit[v] = scene.albedo[v].cwiseProduct(irradiance);
        scene.sun_visibility[v] = static_cast<std::uint8_t>(std::lround(255 * vis));
      }
    }
  }
}

}  // namespace jointdq::synth
