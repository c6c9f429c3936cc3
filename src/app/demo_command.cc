// jointdq demo: renders a synthetic joint video with known damage, inspects it with `run`, and
// prints where the report is and how the measurement compares with the ground truth.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/enum_option.h"
#include "core/error.h"
#include "pipeline/inspect.h"
#include "synth/sweep_record.h"
#include "synth/synth.h"

namespace fs = std::filesystem;

namespace jointdq::app {
namespace {

struct DemoArgs {
  fs::path out = "jointdq-demo";
  std::uint64_t seed = 7;
  synth::SurfaceChoice surface = synth::SurfaceChoice::kParking;
  int frames = 50;
  int threads = 2;
  bool force = false;
  bool quiet = false;
};

void RunDemo(DemoArgs& a) {
  if (a.frames < 10) throw InputError("--frames must be at least 10");
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) throw FileError(a.out, "cannot create the demo folder: " + ec.message());
  const fs::path joint = a.out / "joint";

  // 1. The synthetic joint (kept for re-runs with the same settings).
  synth::SynthOptions so;
  so.out_dir = joint;
  so.seed = a.seed;
  so.surface = a.surface;
  so.frames = a.frames;
  so.markers = true;
  so.video = true;
  so.threads = a.threads;
  so.Check();
  const bool reuse = !a.force && synth::SweepMatches(so);
  if (!reuse) {
    if (!a.quiet) {
      fmt::print(stderr, "jointdq demo: rendering a {}-frame synthetic {} joint video (seed {})\n",
                 a.frames, synth::SurfaceChoiceName(a.surface), a.seed);
    }
    (void)synth::RunSynth(so);
  }
  const synth::SweepRecord scene = synth::ReadSweepRecord(joint);

  // 2. The inspection, as a user would run it: the video, the printed markers' sizes.
  pipeline::InspectOptions o;
  o.input = joint / "video.mp4";
  o.report_dir = a.out / "report";
  o.marker_mm_by_id = scene.marker_size_mm;
  o.joint_id = "demo-joint";
  o.site = "jointdq demo (synthetic)";
  o.history_db = a.out / "history.sqlite";
  o.threads = a.threads;
  o.force = a.force || !reuse;
  o.quiet = a.quiet;
  const pipeline::InspectResult r = pipeline::RunInspection(o);

  const bool truth_ok = scene.truth_jdi_percent < o.accept_below_percent;
  fmt::print("jointdq demo: synthetic {} joint, {} frames\n", synth::SurfaceChoiceName(a.surface),
             a.frames);
  fmt::print("  measured       JDI {:.2f} %, {:.0f} mm2 damaged, {} spalls, {}\n",
             r.decided.jdi_percent, r.decided.damage_area_mm2, r.spalls.size(),
             r.decided.acceptable ? "ACCEPTABLE" : "NOT ACCEPTABLE");
  fmt::print("  ground truth   JDI {:.2f} %, {:.0f} mm2 damaged, {}\n", scene.truth_jdi_percent,
             scene.truth_damage_area_mm2, truth_ok ? "ACCEPTABLE" : "NOT ACCEPTABLE");
  fmt::print("  time           {:.1f} s\n", r.timings_s.at("total"));
  fmt::print("  report         {}\n", fs::absolute(r.report_html).lexically_normal().string());
  fmt::print("  history        jointdq history demo-joint --db {}\n",
             fs::absolute(o.history_db).lexically_normal().string());
}

}  // namespace

void AddDemoCommand(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "Render a synthetic joint video with exact ground truth, inspect it with `jointdq run`,\n"
      "and print where the report is. Needs no arguments; a second run reuses the video.");
  cmd->add_option("-o,--out", a->out, "Demo folder (joint/, report/, history.sqlite)")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Random seed of the synthetic joint")->capture_default_str();
  AddEnumOption(cmd, "--surface", a->surface, synth::SurfaceChoicesByName(),
                "sidewalk, parking, jpcp or random");
  cmd->add_option("--frames", a->frames, "Frames of the video")->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU threads")->capture_default_str();
  cmd->add_flag("--force", a->force, "Render and inspect again from scratch");
  cmd->add_flag("-q,--quiet", a->quiet, "Print only the summary");
  cmd->callback([a] { RunDemo(*a); });
}

}  // namespace jointdq::app
