#include "synth/noise.h"

#include <cmath>

#include "synth/random.h"

namespace jointdq::synth {
namespace {

inline float Lattice(std::uint64_t seed, std::int64_t i, std::int64_t j) {
  return HashUnit(Hash3(seed, i, j)) * 2.0f - 1.0f;
}

inline float Smooth(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

}  // namespace

float ValueNoise(std::uint64_t seed, double x_mm, double y_mm, double scale_mm) {
  const double u = x_mm / scale_mm, v = y_mm / scale_mm;
  const double fu = std::floor(u), fv = std::floor(v);
  const auto i = static_cast<std::int64_t>(fu), j = static_cast<std::int64_t>(fv);
  const float tu = Smooth(static_cast<float>(u - fu)), tv = Smooth(static_cast<float>(v - fv));
  const float a = Lattice(seed, i, j), b = Lattice(seed, i + 1, j);
  const float c = Lattice(seed, i, j + 1), d = Lattice(seed, i + 1, j + 1);
  const float ab = a + (b - a) * tu, cd = c + (d - c) * tu;
  return ab + (cd - ab) * tv;
}

float Fbm(std::uint64_t seed, double x_mm, double y_mm, double scale_mm, int octaves, float gain,
          double lacunarity) {
  float sum = 0.0f, amplitude = 1.0f, norm = 0.0f;
  double scale = scale_mm;
  for (int o = 0; o < octaves; ++o) {
    // Rotate each octave's lattice a little so the grid axes do not line up.
    const double c = 0.8, s = 0.6;
    const double xr = o % 2 ? c * x_mm - s * y_mm : x_mm;
    const double yr = o % 2 ? s * x_mm + c * y_mm : y_mm;
    sum += amplitude * ValueNoise(seed + 7919u * o, xr, yr, scale);
    norm += amplitude;
    amplitude *= gain;
    scale /= lacunarity;
  }
  return sum / norm * 1.6f;
}

float FbmStretched(std::uint64_t seed, double x_mm, double y_mm, double scale_mm, double stretch_x,
                   int octaves) {
  float sum = 0.0f, amplitude = 1.0f, norm = 0.0f;
  double scale = scale_mm;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * ValueNoise(seed + 104729u * o, x_mm / stretch_x, y_mm, scale);
    norm += amplitude;
    amplitude *= 0.5f;
    scale *= 0.5;
  }
  return sum / norm * 1.6f;
}

CellSample Cellular(std::uint64_t seed, double x_mm, double y_mm, double cell_mm) {
  const double u = x_mm / cell_mm, v = y_mm / cell_mm;
  const auto i0 = static_cast<std::int64_t>(std::floor(u));
  const auto j0 = static_cast<std::int64_t>(std::floor(v));
  CellSample s;
  float best1 = 1e9f, best2 = 1e9f;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      const std::int64_t i = i0 + di, j = j0 + dj;
      const std::uint64_t h = Hash3(seed, i, j);
      const double px = i + 0.1 + 0.8 * HashUnit(h);
      const double py = j + 0.1 + 0.8 * HashUnit(Mix64(h));
      const float dx = static_cast<float>(u - px), dy = static_cast<float>(v - py);
      const float d2 = dx * dx + dy * dy;
      if (d2 < best1) {
        best2 = best1;
        best1 = d2;
        s.id = Mix64(h + 1);
        s.dx = dx;
        s.dy = dy;
      } else if (d2 < best2) {
        best2 = d2;
      }
    }
  }
  s.f1 = std::sqrt(best1);
  s.f2 = std::sqrt(best2);
  return s;
}

}  // namespace jointdq::synth
