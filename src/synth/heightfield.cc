// Scene geometry: slab relief per surface, the sawcut groove with optional sealant, spalls,
// cracks, fibres and debris, and flat markers. Heights only; colours come later.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "synth/features.h"
#include "synth/noise.h"
#include "synth/random.h"
#include "synth/scene.h"

namespace jointdq::synth {
namespace {

inline double Smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Relief of the undamaged slab surface around z = 0 (mm), by surface type.
double SlabRelief(const SceneSpec& spec, double x, double y) {
  const SurfaceLook& look = spec.look;
  const std::uint64_t s = spec.seed * 31 + 101;
  double z = 0;
  switch (spec.surface) {
    case Surface::kSidewalk:
      z = 0.12 * Fbm(s, x, y, 3.0, 3) + 0.1 * FbmStretched(s + 1, y, x, 1.5, 12, 2);
      break;
    case Surface::kParking: {
      z = 0.3 * Fbm(s, x, y, 2.0, 3) + 0.12 * Fbm(s + 2, x, y, 12, 2);
      const double scaling = Fbm(s + 3, x, y, 35, 4);
      const double thr = 0.75 - 2.2 * look.scaling_fraction;
      const double k = Smoothstep(thr, thr + 0.15, scaling);
      if (k > 0) z -= k * (0.7 + 0.3 * Fbm(s + 4, x, y, 1.0, 2));
      break;
    }
    case Surface::kJpcp: {
      // Longitudinal tining: grooves running across the joint (along y), spaced along x.
      const double wobble = 1.2 * ValueNoise(s + 5, 0.0, y, 90.0);
      const double xs = x + wobble;
      const auto k = static_cast<std::int64_t>(std::floor(xs / look.tine_spacing_mm));
      double tine = 0;
      for (std::int64_t kk = k - 1; kk <= k + 1; ++kk) {
        const std::uint64_t h = Hash3(s + 6, kk, 0);
        const double centre = (kk + 0.5 + 0.3 * (HashUnit(h) - 0.5)) * look.tine_spacing_mm;
        const double width = look.tine_width_mm * (0.8 + 0.4 * HashUnit(Mix64(h))) *
                             (0.75 + 0.25 * ValueNoise(s + 10 + kk, 0, y, 5.0));
        const double d = std::abs(xs - centre) / (width / 2);
        if (d < 1) {
          const double depth = look.tine_depth_mm * (0.6 + 0.4 * HashUnit(Mix64(h + 1))) *
                               (0.8 + 0.2 * ValueNoise(s + 7 + kk, 0, y, 40));
          tine = std::max(tine, depth * std::sqrt(1 - d * d));
        }
      }
      z = -tine + 0.12 * Fbm(s + 8, x, y, 2.0, 3) + 0.1 * FbmStretched(s + 9, y, x, 1.2, 8, 2);
      break;
    }
  }
  return z;
}

}  // namespace

void BuildGeometry(Scene& scene) {
  const SceneSpec& spec = scene.spec;
  const size_t n = static_cast<size_t>(scene.nx) * scene.ny;
  scene.z_mm.assign(n, 0.0f);
  scene.label.assign(n, kLabelSlab);
  scene.material.assign(n, kMatSlab);
  const FeatureIndex index(spec);

#pragma omp parallel
  {
    std::vector<FeatureIndex::LineHit> lines;
    std::vector<FeatureIndex::BlobHit> blobs;
#pragma omp for schedule(dynamic, 16)
    for (int j = 0; j < scene.ny; ++j) {
      const double y = scene.Y(j);
      for (int i = 0; i < scene.nx; ++i) {
        const double x = scene.X(i);
        const size_t v = scene.Index(i, j);
        double slab = SlabRelief(spec, x, y) - (y < 0 ? spec.fault_mm : 0.0);
        std::uint8_t label = kLabelSlab, material = kMatSlab;
        // Cracks cut in, fibres stand a little proud.
        index.Lines(x, y, lines);
        for (const auto& h : lines) {
          const double k = 1 - 2 * h.distance_mm / h.line->width_mm;
          if (h.line->depth_mm > 0) {
            slab -= h.line->depth_mm * k;
          } else {
            slab = std::max(slab, -h.line->depth_mm * std::sqrt(k) + slab * 0.5);
          }
        }
        double z = slab;
        // Debris lying on the slab.
        index.Blobs(x, y, 1.0, blobs);
        for (const auto& h : blobs) {
          const Blob& b = *h.blob;
          if (b.kind == Blob::Kind::kPebble) {
            const double top = slab + b.height_mm * std::sqrt(1 - h.r * h.r) *
                                          (1 + 0.1 * Fbm(b.seed, x, y, 1.5, 2));
            if (top > z) {
              z = top;
              material = kMatPebble;
            }
          } else if (b.kind == Blob::Kind::kLeaf) {
            const double top = slab + b.height_mm * (1 - h.r * h.r);
            if (top > z) {
              z = top;
              material = kMatLeaf;
            }
          } else if (b.kind == Blob::Kind::kDarkAggregate && h.r < 0.9) {
            material = kMatDarkAggregate;
          }
        }
        // The groove, and spalls along its edges.
        const double half = GrooveHalfWidth(spec, x);
        if (std::abs(y) < half) {
          label = kLabelGroove;
          material = kMatSlab;
          z = -spec.groove_depth_mm;
          if (spec.sealant) {
            const double u = y / half;
            z = -spec.sealant_depth_mm - 0.8 * (1 - u * u);  // concave meniscus
            label = kLabelSealant;
          }
        } else if (std::abs(y) < half + 110) {
          const SpallSample sp = EvaluateSpalls(spec, x, y, half);
          if (sp.inside) {
            label = kLabelDamage;
            z = std::min(slab, 0.0) - sp.depth_mm;
            material = sp.stone ? static_cast<std::uint8_t>(kMatStone0 + sp.stone_palette)
                                : static_cast<std::uint8_t>(kMatFracture);
          }
        }
        // Markers: flat paper on the slab.
        for (const MarkerSpec& m : spec.markers) {
          const double cell_uv = scene.cell_mm / m.size_mm;
          const Eigen::Vector2d uv = m.ToMarker(x, y);
          if (uv.x() > -0.35 && uv.x() < 1.35 && uv.y() > -0.35 && uv.y() < 1.35) {
            z = 0.0;  // the paper lies flat; its surroundings are levelled a little too
            const double paper = 1.0 / m.bits_side + cell_uv;
            if (uv.x() > -paper && uv.x() < 1 + paper && uv.y() > -paper && uv.y() < 1 + paper) {
              label = kLabelMarker;
              material = kMatSlab;
            }
          }
        }
        scene.z_mm[v] = static_cast<float>(z);
        scene.label[v] = label;
        scene.material[v] = material;
      }
    }
  }
  const auto [lo, hi] = std::minmax_element(scene.z_mm.begin(), scene.z_mm.end());
  scene.z_min_mm = *lo;
  scene.z_max_mm = *hi;

  // Tile maxima for empty-space skipping.
  const int cells_x = scene.nx - 1, cells_y = scene.ny - 1;
  scene.ntx = (cells_x + Scene::kTile - 1) / Scene::kTile;
  scene.nty = (cells_y + Scene::kTile - 1) / Scene::kTile;
  scene.tile_max_mm.assign(static_cast<size_t>(scene.ntx) * scene.nty, -1e30f);
  for (int tj = 0; tj < scene.nty; ++tj) {
    for (int ti = 0; ti < scene.ntx; ++ti) {
      float m = -1e30f;
      const int j1 = std::min(scene.ny - 1, (tj + 1) * Scene::kTile);
      const int i1 = std::min(scene.nx - 1, (ti + 1) * Scene::kTile);
      for (int j = tj * Scene::kTile; j <= j1; ++j) {
        for (int i = ti * Scene::kTile; i <= i1; ++i)
          m = std::max(m, scene.z_mm[scene.Index(i, j)]);
      }
      scene.tile_max_mm[static_cast<size_t>(tj) * scene.ntx + ti] = m;
    }
  }
}

}  // namespace jointdq::synth
