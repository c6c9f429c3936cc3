// Surface colour (linear albedo) per heightfield vertex: multi-scale mottling, sand grains,
// pores, weathering, surface-specific finishes, spall fracture and exposed aggregate, groove,
// sealant and distractors.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "synth/features.h"
#include "synth/noise.h"
#include "synth/random.h"
#include "synth/scene.h"

namespace jointdq::synth {
namespace {

inline float Smoothstepf(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

// The sound slab surface's colour.
Rgb SlabAlbedo(const SceneSpec& spec, double x, double y, float z_mm) {
  const SurfaceLook& look = spec.look;
  const std::uint64_t s = spec.seed * 131 + 7;
  Rgb a = look.base_albedo;
  // Large-scale mottling and hue drift (finishing, curing, wear).
  const float mott = 1 + look.mottling * Fbm(s, x, y, 260, 4);
  const float mid = 1 + 0.07f * Fbm(s + 1, x, y, 30, 3) + 0.06f * Fbm(s + 9, x, y, 4, 3);
  const float hue = 0.035f * Fbm(s + 2, x, y, 180, 2);
  a = a.cwiseProduct(Rgb(1 + hue, 1, 1 - hue)) * (mott * mid);
  // Sand grains: each grain its own brightness; a few dark and light ones.
  const CellSample g = Cellular(s + 3, x, y, look.grain_mm);
  const float gv = HashUnit(g.id);
  float grain = 1 + look.grain_contrast * (gv - 0.5f) * 2;
  if (gv < 0.025f) grain *= 0.72f;
  if (gv > 0.97f) grain *= 1.2f;
  grain *= 1 - 0.06f * (1 - Smoothstepf(0.0f, 0.25f, g.f2 - g.f1));  // paste between grains
  // Coarse aggregate faintly showing through worn paste.
  const CellSample c = Cellular(s + 4, x, y, look.coarse_aggregate_mm);
  const float coarse = 1 + 0.05f * (HashUnit(c.id) - 0.5f) * Smoothstepf(0.55f, 0.3f, c.f1);
  // Air voids: small dark pores.
  const CellSample p = Cellular(s + 5, x, y, 3.5);
  float pore = 1;
  if (HashUnit(p.id) < look.pore_density) pore = 0.35f + 0.65f * Smoothstepf(0.06f, 0.16f, p.f1);
  const float grain_hue = 0.05f * (HashUnit(g.id >> 11) - 0.5f);
  a = a.cwiseProduct(Rgb(1 + grain_hue, 1, 1 - grain_hue)) * (grain * coarse * pore);
  switch (spec.surface) {
    case Surface::kSidewalk:
      a *= 1 + 0.03f * FbmStretched(s + 6, y, x, 1.0, 15, 2);  // light broom streaks
      break;
    case Surface::kParking: {
      // Scaled patches expose sand: darker, browner, grainier (z dips there).
      const float scaled = Smoothstepf(-0.05f, -0.5f, z_mm);
      a = a.cwiseProduct(Rgb(1, 1 - 0.03f * scaled, 1 - 0.07f * scaled)) *
          (1 - 0.12f * scaled * (1.2f - gv));
      break;
    }
    case Surface::kJpcp: {
      // Dirt collects in the tines; drag texture streaks along y.
      const float tine = Smoothstepf(-0.2f, -1.5f, z_mm);
      a *= (1 - 0.1f * tine) * (1 + 0.04f * FbmStretched(s + 7, y, x, 2.0, 10, 2));
      break;
    }
  }
  // Weathering: dirt and tyre wear, low frequency and a little brown.
  const float dirt = look.weathering * (0.5f + 0.5f * Fbm(s + 8, x, y, 70, 3));
  a = a.cwiseProduct(Rgb(1 - 0.25f * dirt, 1 - 0.28f * dirt, 1 - 0.33f * dirt));
  return a;
}

}  // namespace

void BuildAlbedo(Scene& scene) {
  const SceneSpec& spec = scene.spec;
  const SurfaceLook& look = spec.look;
  scene.albedo.assign(scene.z_mm.size(), Rgb::Zero());
  const FeatureIndex index(spec);
  const std::uint64_t s = spec.seed * 977 + 3;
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
        const float z = scene.z_mm[v];
        const std::uint8_t label = scene.label[v];
        const std::uint8_t material = scene.material[v];
        Rgb a;
        if (label == kLabelMarker) {
          a = Rgb(1, 1, 1);  // the renderer paints the marker itself
        } else if (label == kLabelSealant) {
          a = spec.sealant_albedo * (1 + 0.15f * Fbm(s, x, y, 3, 2));
        } else if (label == kLabelGroove) {
          // Sawn faces: smooth, slurry-darkened; fades deeper down.
          a = look.base_albedo * (0.65f + 0.08f * Fbm(s + 1, x, y, 4, 2));
        } else if (material == kMatFracture || (material >= kMatStone0 && material < kMatPebble)) {
          const CellSample g = Cellular(s + 2, x, y, look.grain_mm * 1.3);
          const float grain = 1 + 0.3f * (HashUnit(g.id) - 0.5f) * 2;
          if (material == kMatFracture) {
            const float f = Fbm(s + 3, x, y, 4, 3);
            a = look.spall_paste_albedo * grain * (1 + 0.12f * f);
          } else {
            const std::uint64_t stone = Hash3(s + 4, static_cast<std::int64_t>(material), 0);
            a = look.aggregate_palette[material - kMatStone0] *
                (1 + 0.12f * Fbm(stone, x, y, 3, 2)) * (1 + 0.08f * (HashUnit(g.id) - 0.5f));
          }
          // Fresh fractures are dusty at the rim, dirtier deep down.
          a *= 1 - std::min(0.3f, -z * 0.012f);
        } else {
          a = SlabAlbedo(spec, x, y, z);
          if (material == kMatPebble || material == kMatLeaf || material == kMatDarkAggregate) {
            index.Blobs(x, y, 1.0, blobs);
            for (const auto& h : blobs) {
              const Blob& b = *h.blob;
              const bool match =
                  (material == kMatPebble && b.kind == Blob::Kind::kPebble) ||
                  (material == kMatLeaf && b.kind == Blob::Kind::kLeaf) ||
                  (material == kMatDarkAggregate && b.kind == Blob::Kind::kDarkAggregate);
              if (match) a = b.albedo * (1 + 0.15f * Fbm(b.seed + 1, x, y, 1.5, 2));
            }
          }
          index.Lines(x, y, lines);
          for (const auto& h : lines) {
            const float k = static_cast<float>(1 - 2 * h.distance_mm / h.line->width_mm);
            const float w =
                h.line->opacity * (h.line->depth_mm > 0 ? std::sqrt(k) : Smoothstepf(0, 0.5f, k));
            a = a * (1 - w) + h.line->albedo * w;
          }
        }
        // Stains darken or tint whatever they lie on, with a darker rim like oil rings.
        index.Blobs(x, y, 1.2, blobs);
        for (const auto& h : blobs) {
          const Blob& b = *h.blob;
          if (b.kind != Blob::Kind::kStain || label == kLabelMarker) continue;
          const float inside = Smoothstepf(1.05f, 0.85f, static_cast<float>(h.r));
          const float rim =
              0.12f * std::exp(-std::pow((static_cast<float>(h.r) - 0.92f) / 0.06f, 2));
          const float k =
              b.strength *
              std::min(1.0f, inside * (0.7f + 0.3f * Fbm(b.seed + 2, x, y, 15, 2)) + rim);
          const Rgb stained = a.cwiseProduct(b.albedo) / std::max(0.05f, look.base_albedo.mean());
          a = a * (1 - k) + stained * k;
        }
        if (spec.lighting.wet && label != kLabelMarker) a *= 0.55f;
        scene.albedo[v] = a.cwiseMax(0.004f).cwiseMin(0.9f);
      }
    }
  }
}

}  // namespace jointdq::synth
