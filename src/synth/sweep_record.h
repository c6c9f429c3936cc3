// What a caller reads back from a rendered sweep's scene.json (docs/synth.md): enough to inspect
// the joint as a user would (the printed markers' sizes) and to compare the result with the
// ground truth, without parsing the file itself.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include "synth/synth.h"

namespace jointdq::synth {

struct SweepRecord {
  std::uint64_t seed = 0;
  std::string surface;  // the surface drawn (for "random": the one it picked)
  int frames = 0;
  bool has_video = false;
  std::map<int, double> marker_size_mm;  // AprilTag id -> printed black square side
  double truth_jdi_percent = 0;
  double truth_damage_area_mm2 = 0;
};

// Reads dir/scene.json of a sweep. Throws FileError naming the file when it is missing,
// unreadable or not a jointdq-synth sweep.
[[nodiscard]] SweepRecord ReadSweepRecord(const std::filesystem::path& dir);

// options.out_dir holds a sweep of options' seed, surface and frame count (and its video.mp4
// when options.video): RunSynth(options) need not render it again.
[[nodiscard]] bool SweepMatches(const SynthOptions& options);

}  // namespace jointdq::synth
