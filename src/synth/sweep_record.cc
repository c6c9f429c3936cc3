#include "synth/sweep_record.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/bounded_json.h"
#include "core/error.h"

namespace jointdq::synth {

SweepRecord ReadSweepRecord(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "scene.json";
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot be read");
  const BoundedJson parsed = ParseBoundedJson(in);
  const nlohmann::json& j = parsed.value;
  if (!parsed.ok() || !j.is_object() || JsonStringOr(j, "format", "") != "jointdq-synth") {
    throw FileError(path, "is not a jointdq synth scene.json");
  }
  SweepRecord r;
  try {
    r.seed = JsonInteger<std::uint64_t>(j.at("seed"));
    r.surface = j.at("surface").get<std::string>();
    r.frames = static_cast<int>(j.at("frames").size());
    r.has_video = j.contains("video");
    for (const auto& m : j.value("markers", nlohmann::json::array())) {
      r.marker_size_mm[JsonInteger(m.at("id"))] = m.at("size_mm").get<double>();
    }
    r.truth_jdi_percent = j.at("ground_truth").at("jdi_percent").get<double>();
    r.truth_damage_area_mm2 = j.at("ground_truth").at("damage_area_mm2").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path, std::string("is incomplete: ") + e.what());
  }
  return r;
}

bool SweepMatches(const SynthOptions& options) {
  std::error_code ec;
  if (!std::filesystem::exists(options.out_dir / "scene.json", ec)) return false;
  if (options.video && !std::filesystem::exists(options.out_dir / "video.mp4", ec)) return false;
  try {
    const SweepRecord r = ReadSweepRecord(options.out_dir);
    return r.seed == options.seed && r.surface == SurfaceChoiceName(options.surface) &&
           r.frames == options.frames;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace jointdq::synth
