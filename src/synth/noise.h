// Procedural noise on the slab plane (coordinates in mm): value noise, fBm and cellular noise.
// All functions are pure and thread-safe; `seed` selects an independent noise field.
#pragma once

#include <cstdint>

namespace jointdq::synth {

// Smooth value noise in [-1, 1] with features of about `scale_mm`.
[[nodiscard]] float ValueNoise(std::uint64_t seed, double x_mm, double y_mm, double scale_mm);

// Fractal sum of `octaves` value-noise layers from `scale_mm` down by `lacunarity`, each
// `gain` times weaker; normalised to about [-1, 1].
[[nodiscard]] float Fbm(std::uint64_t seed, double x_mm, double y_mm, double scale_mm, int octaves,
                        float gain = 0.5f, double lacunarity = 2.0);

// Anisotropic fBm: features stretched by `stretch` along x.
[[nodiscard]] float FbmStretched(std::uint64_t seed, double x_mm, double y_mm, double scale_mm,
                                 double stretch_x, int octaves);

struct CellSample {
  float f1 = 0.0f;       // distance to the nearest feature point, in cell units
  float f2 = 0.0f;       // distance to the second nearest
  std::uint64_t id = 0;  // hash of the nearest cell: a stable per-grain random value
  float dx = 0.0f;       // offset from the nearest feature point, in cell units
  float dy = 0.0f;
};

// Worley (cellular) noise with one jittered feature point per cell of `cell_mm`.
[[nodiscard]] CellSample Cellular(std::uint64_t seed, double x_mm, double y_mm, double cell_mm);

}  // namespace jointdq::synth
