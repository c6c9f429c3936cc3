// jointdq synth --out DIR: synthetic joints with exact ground truth.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "app/commands.h"
#include "app/enum_option.h"
#include "synth/synth.h"

namespace jointdq::app {
namespace {

struct SynthArgs {
  synth::SynthOptions options;
  bool no_motion_blur = false;
  bool quiet = false;
};

void RunSynthCommand(SynthArgs& args) {
  synth::SynthOptions& o = args.options;
  o.motion_blur = !args.no_motion_blur;
  o.Check();
  if (args.quiet) spdlog::set_level(spdlog::level::warn);
  const synth::SynthSummary s = synth::RunSynth(o);
  if (args.quiet) return;
  fmt::print("jointdq synth: {}\n", o.out_dir.string());
  fmt::print("  frames         {} at {}x{} ({:.2f} s/frame render, {:.1f} s scene build)\n",
             s.frames_written, o.width, o.height,
             s.frames_written > 0 ? s.render_seconds / s.frames_written : 0.0, s.build_seconds);
  if (o.dataset == 0) {
    fmt::print("  ground truth   {:.1f} mm2 damage in {} region{}, JDI {:.2f} %\n",
               s.damage_area_mm2, s.spalls, s.spalls == 1 ? "" : "s", s.jdi_percent);
  }
}

}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  synth::SynthOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Render a synthetic sawcut joint with exact ground truth: a handheld phone sweep along\n"
      "the joint (images/, masks/, scene.json with cameras and damage statistics, gt_mesh.ply\n"
      "with damage in red, VIA and COCO polygons), or with --dataset N independent training\n"
      "frames. The same seed gives byte-identical output. See docs/synth.md.");
  cmd->add_option("--out", o.out_dir,
                  "Output folder (created; an earlier synth output there is replaced)")
      ->required();
  cmd->add_option("--seed", o.seed, "Random seed")->capture_default_str();
  AddEnumOption(cmd, "--surface", o.surface, synth::SurfaceChoicesByName(),
                "sidewalk (smooth), parking (texture, macrofibres, scaling), jpcp (tining), or "
                "random (any, including mixtures)");
  cmd->add_option("--frames", o.frames, "Frames of the sweep along the joint")
      ->capture_default_str();
  cmd->add_option("--width", o.width, "Picture width in pixels")->capture_default_str();
  cmd->add_option("--height", o.height, "Picture height in pixels")->capture_default_str();
  cmd->add_flag("--markers", o.markers,
                "Lay AprilTag tag36h11 markers of known size on the slab (metric scale)");
  cmd->add_flag("--video", o.video, "Also write video.mp4 (H.264, 30 fps; needs ffmpeg)");
  cmd->add_option("--dataset", o.dataset,
                  "Write N independent single frames with every property randomised "
                  "(training data) instead of a sweep")
      ->capture_default_str();
  cmd->add_flag("--distortion", o.distortion,
                "Random radial distortion k1, k2 (recorded in scene.json; always on with "
                "--dataset)");
  cmd->add_flag("--no-motion-blur", args->no_motion_blur, "Do not blur frames by camera motion");
  cmd->add_option("--jpeg-quality", o.jpeg_quality,
                  "JPEG quality the frames pass through: 1-100, 0 for none, -1 random 75-95")
      ->capture_default_str();
  cmd->add_option("--min-height-mm", o.min_height_mm, "Lowest camera height above the slab")
      ->capture_default_str();
  cmd->add_option("--max-height-mm", o.max_height_mm, "Highest camera height above the slab")
      ->capture_default_str();
  cmd->add_option("--weave-mm", o.weave_mm,
                  "The sweep also weaves across the joint, +- this far, four times (0: along it)")
      ->capture_default_str();
  cmd->add_option("--side-mm", o.side_mm,
                  "The camera walks this far to one side of the joint (+y or -y) and looks back "
                  "at it, tilted towards it (a one-sided sweep; 0: above it)")
      ->capture_default_str();
  cmd->add_option("--max-tilt-deg", o.max_tilt_deg, "Largest tilt of the camera from vertical")
      ->capture_default_str();
  cmd->add_option("--cell-mm", o.cell_mm,
                  "Heightfield spacing in mm (0: from the pixel size, 0.5 to 2)")
      ->capture_default_str();
  cmd->add_option("--extra-stains", o.extra_stains,
                  "N more stains per scene (oil, rust, water, mud; half of them across the joint): "
                  "hard negatives for training the damage model")
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "Threads (0: all cores)")->capture_default_str();
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on success");
  cmd->callback([args] { RunSynthCommand(*args); });
}

}  // namespace jointdq::app
