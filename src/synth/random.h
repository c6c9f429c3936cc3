// Deterministic randomness for the synthesizer.
//
// Scene-level choices draw from Rng, a std::mt19937 whose raw 32-bit outputs are converted here
// (not by std:: distributions, whose algorithms differ between standard libraries), so one seed
// gives the same scene everywhere. Per-location randomness (texture, sensor noise) uses stateless
// integer hashes, so it does not depend on evaluation order or thread count.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace jointdq::synth {

class Rng {
 public:
  explicit Rng(std::uint64_t seed)
      : engine_(static_cast<std::uint32_t>(seed ^ (seed >> 32) ^ 0x9e3779b9u)) {}

  std::uint32_t Raw() { return static_cast<std::uint32_t>(engine_()); }
  // Uniform in [0, 1).
  double Uniform() { return Raw() * (1.0 / 4294967296.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive).
  int UniformInt(int lo, int hi) {
    return lo + static_cast<int>(Uniform() * (static_cast<double>(hi) - lo + 1.0));
  }
  bool Chance(double p) { return Uniform() < p; }
  // Standard normal by Box-Muller.
  double Normal() {
    const double u1 = (Raw() + 1.0) * (1.0 / 4294967297.0);
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }
  // A 64-bit value for seeding hashes and child generators.
  std::uint64_t Seed64() { return (static_cast<std::uint64_t>(Raw()) << 32) | Raw(); }

 private:
  std::mt19937 engine_;
};

// SplitMix64 finaliser: a good 64-bit integer hash.
inline std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

inline std::uint64_t Hash3(std::uint64_t seed, std::int64_t a, std::int64_t b) {
  return Mix64(seed ^ Mix64(static_cast<std::uint64_t>(a) * 0x9e3779b97f4a7c15ull ^
                            static_cast<std::uint64_t>(b) * 0xc2b2ae3d27d4eb4full));
}

// Hash to [0, 1).
inline float HashUnit(std::uint64_t h) {
  return static_cast<float>((h >> 40) * (1.0 / 16777216.0));
}

}  // namespace jointdq::synth
