// jointdq run (VIDEO | IMAGE_DIR) --out REPORT_DIR, or --manifest joints.csv: the whole
// inspection (docs/report.md).
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/enum_option.h"
#include "app/run_output.h"
#include "app/slurm_run.h"
#include "core/error.h"
#include "pipeline/inspect.h"
#include "reconstruct/marker_sizes.h"

namespace jointdq::app {
namespace {

struct RunArgs {
  pipeline::InspectOptions options;
  std::vector<std::string> marker_sizes;
  std::string rule = "red";
  std::filesystem::path manifest;
  SlurmRunOptions slurm;
  ManifestTask task;
};

void RunManifest(RunArgs& args) {
  const auto rows = pipeline::ReadManifest(args.manifest, args.options);
  const bool quiet = args.options.quiet;
  const std::vector<pipeline::BatchOutcome> outcomes = pipeline::RunBatch(
      rows,
      [&](size_t i, const pipeline::ManifestRow& row) {
        if (!quiet && row.error.empty()) {
          fmt::print(stderr, "== joint {} of {} (line {}): {}\n", i + 1, rows.size(), row.line,
                     row.options.input.string());
        }
      },
      [&](size_t i, const pipeline::BatchOutcome& out) {
        if (!rows[i].error.empty()) {
          fmt::print(stderr, "jointdq: error: {}\n", out.error);  // it names the line
        } else if (!out.error.empty()) {
          fmt::print(stderr, "jointdq: error: line {}: {}\n", out.line, out.error);
        } else if (!quiet) {
          PrintInspection(*out.result, rows[i].options);
        }
      });
  std::vector<BatchSummaryRow> summary;
  for (const pipeline::BatchOutcome& o : outcomes) {
    BatchSummaryRow row{o.line, o.joint_id, o.input.string(), std::nullopt, false, o.error};
    if (o.result) {
      row.jdi_percent = o.result->decided.jdi_percent;
      row.acceptable = o.result->decided.acceptable;
    }
    summary.push_back(std::move(row));
  }
  const int failed = PrintBatchSummary("jointdq run --manifest " + args.manifest.string(), summary);
  if (failed > 0) {
    throw InputError(
        fmt::format("{} of {} joints failed (see the table above)", failed, rows.size()));
  }
}

void RunRunCommand(RunArgs& args) {
  pipeline::InspectOptions& o = args.options;
  o.rule = *quantify::ParseDamageRule(args.rule);
  o.marker_mm_by_id = reconstruct::ParseMarkerSizes(args.marker_sizes);
  if (o.quiet) spdlog::set_level(spdlog::level::err);
  if (!args.manifest.empty()) {
    if (!o.input.empty() || !o.report_dir.empty()) {
      throw InputError("--manifest lists the inputs and report folders; give no INPUT or --out");
    }
    if (args.task.index >= 0) {
      RunManifestTask(args.manifest, o, args.task);
    } else if (args.slurm.Wanted()) {
      RunManifestOnSlurm(args.manifest, o, args.slurm);
    } else {
      RunManifest(args);
    }
    return;
  }
  if (args.slurm.Wanted() || args.task.index >= 0) {
    throw InputError("--slurm runs a batch: give --manifest joints.csv");
  }
  if (o.input.empty()) throw InputError("give a VIDEO or IMAGE_DIR, or --manifest joints.csv");
  if (o.report_dir.empty()) throw InputError("--out: give the report folder");
  const pipeline::InspectResult r = pipeline::RunInspection(o);
  if (!o.quiet) PrintInspection(r, o);
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  pipeline::InspectOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Inspect a joint: segment the damage in the frames, reconstruct the joint in 3D (mm, slab\n"
      "frame), measure the JDI and the spalls, and write the report folder (report.json,\n"
      "report.html, mesh.glb, mesh_damage.ply, top_view.png, colour-masked frames).\n"
      "Finished stages are reused when the same REPORT_DIR is run again (--force re-runs).\n"
      "With --joint-id the inspection is added to the joint's history (`jointdq history`).");
  cmd->add_option("INPUT", o.input,
                  "Video of the joint, or a folder of its frames or photos (held either way up: "
                  "brought to one orientation from their EXIF tags; of several phones, lenses "
                  "or zooms: one camera each, by size and EXIF focal length)");
  cmd->add_option("-o,--out", o.report_dir, "Report folder (new, empty, or an earlier report)");
  cmd->add_option("--manifest", args->manifest,
                  "CSV with one joint per line (columns input, report_dir, and optionally "
                  "joint_id, site, date, marker_mm, marker_sizes, assume_length_mm, intrinsics, "
                  "threshold, mode); carries on past failed joints and wrong lines (named by "
                  "their line number) and ends with a summary");
  auto* slurm = cmd->add_option_group(
      "slurm", "A manifest on a Slurm cluster: one job-array task per joint (docs/fleet.md)");
  slurm->add_flag("--slurm", args->slurm.submit,
                  "Submit the manifest as a Slurm job array (sbatch) instead of running it here; "
                  "report folders and the history database must be on storage every node sees");
  slurm
      ->add_option("--sbatch", args->slurm.sbatch_args,
                   "An sbatch option for the array, written whole with '=' (repeatable), e.g. "
                   "--sbatch=--partition=survey --sbatch=--time=30 --sbatch=--mem=4G")
      ->allow_extra_args(false);
  slurm->add_option("--slurm-script", args->slurm.script,
                    "Write the batch script to this file and submit nothing (sbatch FILE "
                    "submits it)");
  slurm->add_option("--slurm-dir", args->slurm.work_dir,
                    "Folder of the tasks' logs and outcomes (default: MANIFEST_STEM.slurm beside "
                    "the manifest)");
  slurm->add_flag("--wait", args->slurm.wait,
                  "Wait for the array to finish, then print the batch summary (JDI and verdict "
                  "per joint); exits 1 when a joint failed");
  slurm
      ->add_option("--max-requeues", args->slurm.max_requeues,
                   "A task killed by a signal (out of memory, a node lost) requeues itself this "
                   "often at most, resuming from its finished stages")
      ->capture_default_str();
  // Written by --slurm into the batch script: which line one task runs, and where it reports.
  cmd->add_option("--manifest-task", args->task.index)->group("");
  cmd->add_option("--manifest-digest", args->task.manifest_digest)->group("");
  cmd->add_option("--task-outcomes", args->task.outcome_dir)->group("");
  auto* scale = cmd->add_option_group("scale", "Metric scale (one is needed)");
  scale->add_option("--marker-mm", o.marker_mm,
                    "Side in mm of the black square of the AprilTag tag36h11 markers in view");
  scale->add_option("--marker-size", args->marker_sizes,
                    "ID:MM, the side of one marker id (repeatable; overrides --marker-mm)");
  scale->add_option("--assume-length-mm", o.assume_length_mm,
                    "Without markers: the observed joint length in mm");
  cmd->add_option("--intrinsics", o.intrinsics,
                  "Intrinsics of the one camera of all frames (K.txt or JSON); default: each "
                  "camera's EXIF, else guessed, and refined");
  cmd->add_option("--joint-id", o.joint_id, "Joint id: record this inspection in its history");
  cmd->add_option("--site", o.site, "Site name (free text)");
  cmd->add_option("--date", o.date, "Inspection date YYYY-MM-DD (default: today)");
  cmd->add_option("--db", o.history_db,
                  "History database: an SQLite file (default: "
                  "$XDG_DATA_HOME/jointdq/history.sqlite) or a PostgreSQL URI "
                  "postgresql://[USER@]HOST[:PORT]/DBNAME shared by many machines (keep the "
                  "password in ~/.pgpass, PGPASSWORD or PGSERVICE, not in the URI)");
  cmd->add_option("-t,--threshold", o.threshold, "Red threshold t (0-255)")->capture_default_str();
  cmd->add_option("--rule", args->rule, "red: R > t and max(G,B) < 255 - t; paper: R > t only")
      ->check(CLI::IsMember({"red", "paper"}))
      ->capture_default_str();
  AddEnumOption(cmd, "--mode", o.mode, pipeline::JdiModesByName(),
                "Which JDI decides: red (the paper's red rule on the colour-masked mesh) or "
                "probability (the fused per-vertex damage probability); both are reported");
  cmd->add_option("--min-probability", o.min_probability,
                  "Probability mode: a vertex is damage when its fused probability is >= this")
      ->capture_default_str();
  cmd->add_option("--length-mm", o.length_mm, "L: observed sawcut length in mm")
      ->capture_default_str();
  cmd->add_option("--dmax-mm", o.dmax_mm, "Dmax: maximum aggregate size in mm")
      ->capture_default_str();
  cmd->add_option("--accept-below", o.accept_below_percent,
                  "A joint is acceptable when its JDI (%) is below this")
      ->capture_default_str();
  auto* sev = cmd->add_option_group("severity", "Spall severity classes (docs/report.md)");
  sev->add_option("--low-max-width-mm", o.severity.low_max_width_mm,
                  "Low: at most this wide (ASTM D5340 'lightly frayed')")
      ->capture_default_str();
  sev->add_option("--low-max-depth-mm", o.severity.low_max_depth_mm,
                  "Low: at most this deep (ASTM D5340)")
      ->capture_default_str();
  sev->add_option("--medium-max-width-mm", o.severity.medium_max_width_mm,
                  "Medium: at most this wide (ASTM D6433)")
      ->capture_default_str();
  sev->add_option("--medium-max-length-mm", o.severity.medium_max_length_mm,
                  "Medium: at most this long (ASTM D6433)")
      ->capture_default_str();
  sev->add_option("--min-spall-area-mm2", o.severity.min_area_mm2,
                  "Smaller damaged regions are listed as specks, not spalls (still in the JDI)")
      ->capture_default_str();
  cmd->add_option("--marker-exclusion", o.marker_exclusion_scale,
                  "Nothing on the scale markers is damage: each marker's square scaled by this")
      ->capture_default_str();
  AddEnumOption(cmd, "--decide", o.decide_on_plan,
                std::map<std::string, bool>{{"plan", true}, {"vertices", false}},
                "Where a face's damage is decided: plan (the colour-masked frames fused on the "
                "slab plane, the pixel under the face's centre) or vertices (the paper: all "
                "three of its vertices red); both are reported");
  cmd->add_flag("!--count-groove", o.exclude_groove,
                "Count red faces inside the sawcut groove as damage, as the paper does (by "
                "default the groove's walls and floor, within its measured width and more than "
                "2 mm down or more than 1 mm inside its edge, are never damage)");
  cmd->add_option("--grow-depth-mm", o.grow_depth_mm,
                  "Damage grows over the surface connected to it that lies more than this below "
                  "the slab, so a spall the masks cover only in part counts whole (not in the "
                  "paper; off where no sawcut groove was found; 0: off)")
      ->capture_default_str();
  cmd->add_option("--window-x-mm", o.window_x_mm,
                  "Measure only the joint between these two x positions, FROM,TO in mm along "
                  "the joint in the report's frame (default: --length-mm of joint centred on "
                  "the scale markers, or without markers on the camera path)")
      ->delimiter(',')
      ->expected(2);
  cmd->add_flag("--whole-mesh", o.whole_mesh,
                "Measure the whole reconstructed surface, also beyond the --length-mm window "
                "(as the paper does)");
  cmd->add_option("-m,--model", o.model, "Segmentation model (default: the shipped model)");
  cmd->add_option("--working-size", o.predict.working_size,
                  "Longer side of the frames the model sees, px (0: the model's own)")
      ->capture_default_str();
  cmd->add_flag("--flip-average", o.predict.flip_average,
                "Also segment each frame mirrored and average the two (twice the time)");
  cmd->add_option("--also-working-size", o.predict.also_sizes,
                  "Also segment each frame at this working size, px, and average the "
                  "probabilities (repeatable; each adds a pass). Default: the sizes the model "
                  "was calibrated with, when --working-size is the model's own; 0: one pass")
      ->allow_extra_args(false);  // one size per --also-working-size
  cmd->add_option("--max-frames", o.max_frames, "Keyframes taken from a video")
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "CPU threads")->capture_default_str();
  cmd->add_flag("--force", o.force, "Re-run every stage, even finished ones");
  cmd->add_flag("-q,--quiet", o.quiet, "Print only errors");
  cmd->callback([args] { RunRunCommand(*args); });
}

}  // namespace jointdq::app
