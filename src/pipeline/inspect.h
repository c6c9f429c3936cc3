// jointdq run: one inspection of one joint, from a phone video (or a folder of frames) to the
// report folder (docs/report.md):
//   frames -> segment (masks, colour-masked frames, probabilities) -> reconstruct (metric mesh
//   in the slab frame, coloured from the colour-masked frames, fused damage probability) ->
//   quantify (JDI by the red rule and by the fused probability, spalls, threshold sweep) ->
//   report (report.json, report.html, mesh.glb, mesh_damage.ply, top_view.png) -> history.
// Finished stages are recorded in REPORT_DIR/.jointdq/stages.json with the inputs and options
// they depend on; a re-run with the same inputs skips them (unless `force`).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quantify/damage_rule.h"
#include "quantify/quantify.h"
#include "quantify/spalls.h"
#include "segment/predict_options.h"

namespace jointdq::reconstruct {
struct ReconstructResult;
}

namespace jointdq::pipeline {

struct JointWindow;

// Which JDI decides the verdict: the red rule on the colour-masked mesh, or the fused damage
// probability of the mesh's vertices.
enum class JdiMode { kRed, kProbability };
[[nodiscard]] const char* JdiModeName(JdiMode mode);  // "red", "probability"
// Every mode by its name (for the command line's --mode).
[[nodiscard]] std::map<std::string, JdiMode> JdiModesByName();
// Throws InputError naming --mode for anything else.
[[nodiscard]] JdiMode ParseJdiMode(const std::string& name);

struct InspectOptions {
  std::filesystem::path input;       // a video file or a folder of frames
  std::filesystem::path report_dir;  // created; must be empty or an earlier report folder

  // Joint identity: with a joint id the inspection is recorded in the history database.
  std::string joint_id, site, date;  // date YYYY-MM-DD; empty: today (UTC)
  // An SQLite file, or a PostgreSQL URI (postgresql://...); empty: DefaultHistoryDbPath().
  std::filesystem::path history_db;

  // Metric scale (one is needed for a JDI in mm2): printed AprilTag markers or a known length.
  double marker_mm = 0;
  std::map<int, double> marker_mm_by_id;
  double assume_length_mm = 0;
  std::filesystem::path intrinsics;  // optional K.txt / JSON; else EXIF, else guessed + refined

  // Quantification.
  JdiMode mode = JdiMode::kRed;  // which JDI decides
  int threshold = 230;           // red threshold t
  quantify::DamageRule rule = quantify::DamageRule::kRed;
  double min_probability = 0.5;  // probability mode: vertex is damage when p >= this
  // Where a face's damage is decided. True: by the plan view of the damage under its centre,
  // the colour-masked frames fused on the slab plane (reconstruct/plan_fusion.h). False: by
  // its three vertices' colours (the paper's rule). The red rule decided each way is reported
  // either way.
  bool decide_on_plan = false;
  double length_mm = 500, dmax_mm = 25, accept_below_percent = 3.0;
  quantify::SeverityOptions severity;
  // Faces on the scale markers are never damage: each marker's black square scaled by this
  // about its centre (1.25 is the tag's white border; the rest covers reconstruction blur).
  double marker_exclusion_scale = 1.4;
  // Faces inside the sawcut groove (its measured width, deeper than 2 mm or more than 1 mm
  // inside its edge) are never damage: the masks paint the groove's walls red beside a spall.
  // False counts them, as the paper does.
  bool exclude_groove = true;
  // Depression growth (QuantifyOptions::grow_depth_mm): the rule's damage grows over the faces
  // connected to it that lie more than this below the slab, so a spall the masks cover in part
  // counts whole. Only where the sawcut groove was found (the growth keeps off it). 0: off.
  double grow_depth_mm = 1.5;
  // The stretch of joint measured (pipeline/joint_window.h): by default L = length_mm of joint
  // centred on the scale markers (without markers, on the camera path). `window_x_mm`: the
  // window's two ends instead (x along the joint, slab frame, mm). `whole_mesh`: no window,
  // everything reconstructed counts (the paper).
  std::vector<double> window_x_mm;
  bool whole_mesh = false;

  // Stages.
  std::filesystem::path model;      // empty: the shipped model
  segment::PredictOptions predict;  // the segmenter's working size and mirrored averaging
  int max_frames = 50;              // video keyframes
  int threads = 2;
  bool force = false;  // re-run every stage
  bool quiet = false;

  // Throws InputError naming the offending option.
  void Check() const;
};

// One JDI: the damaged area and what it gives.
struct JdiFigures {
  double jdi_percent = 0;
  double damage_area_mm2 = 0;
  bool acceptable = false;
};

// What an inspection measured, typed; report.json holds the same figures (and more).
struct InspectResult {
  nlohmann::json report;  // what report.json holds
  std::filesystem::path report_json, report_html;
  std::filesystem::path input;  // absolute
  std::string joint_id, site, date;
  JdiMode decided_by = JdiMode::kRed;
  JdiFigures decided;                   // the verdict's JDI
  JdiFigures red;                       // the red rule's
  std::optional<JdiFigures> fused;      // the fused probability's; none when the mesh has none
  std::vector<quantify::Spall> spalls;  // of the deciding JDI
  std::string scale_source;             // "markers" or "assumed-length"
  double scale_uncertainty_percent = 0;
  int frames_used = 0, frames_registered = 0;
  std::map<std::string, double> timings_s;  // per stage, and "total" (reused: when they ran)
  // Of the segment and reconstruct times, the seconds the two ran side by side ("total" counts
  // them once; 0 when one ran after the other).
  double segment_beside_reconstruct_s = 0;
  double run_wall_s = 0;  // this invocation alone
  std::vector<std::string> warnings;
  std::vector<std::string> stages_reused;  // stages skipped because they were finished
  bool recorded_in_history = false;
  std::filesystem::path history_db;  // for printing: the file, or the URI with its password masked
};

// A window is short of surface when the mesh covers less than this share of it along the joint
// (QuantifyResult::window_covered_mm): a sweep that stopped short of the stretch measured.
inline constexpr double kMinWindowCoverage = 0.9;

// The report's warning for such a window, naming what was covered, the JDI over that length
// and what to film again; nullopt when the window is covered or is the whole mesh.
[[nodiscard]] std::optional<std::string> WindowCoverageWarning(
    const JointWindow& window, const quantify::QuantifyResult& decides, double dmax_mm);

// A damaged region whose 3D surface is more than this many times its area seen from above is
// not a spall but a fault of the reconstruction: sheets standing where few frames saw the
// surface or where they disagree. A pit as deep as it is wide measures 3 times its opening; the
// validation joints' damage measures 1.2-3.0 times (docs/validation.md).
inline constexpr double kMaxSurfacePerPlanArea = 4.0;
// Such regions are reported once together they weigh this many JDI points and this share of
// the damaged area measured (a few sheets in a heavily damaged joint do not move its verdict).
inline constexpr double kMinFaultJdiPoints = 0.1;
inline constexpr double kMinFaultShare = 0.1;

// The report's warning for such regions of the deciding damage: how much of the measured area
// lies in them and what to film again; nullopt when they weigh less than the limits above.
[[nodiscard]] std::optional<std::string> SurfaceFaultWarning(
    const quantify::QuantifyResult& decides, double length_mm, double dmax_mm);

// The quantify options of an inspection, built in this one place: for the red JDI (`which`
// kRed: options.rule at options.threshold, with the threshold sweep) or the fused one
// (kProbability: at options.min_probability), with L, Dmax and the acceptance limit. With a
// reconstruction also its scale markers (excluded, each scaled by marker_exclusion_scale), its
// sawcut groove (excluded when exclude_groove; depression growth only where the groove was
// found) and the joint window. Without one (to check the options) growth is as given.
[[nodiscard]] quantify::QuantifyOptions BuildQuantifyOptions(
    const InspectOptions& options, JdiMode which,
    const reconstruct::ReconstructResult* recon = nullptr, const JointWindow* window = nullptr);

// Runs the inspection. Throws InputError (bad input; nothing half-written is left behind, an
// earlier report in the folder is removed only when a stage actually re-runs) or FileError.
InspectResult RunInspection(const InspectOptions& options);

// One line per joint of a batch manifest (CSV with a header; see docs/report.md).
struct ManifestRow {
  int line = 0;
  InspectOptions options;
  std::string error;  // why the line cannot be run (then `options` is incomplete); empty: fine
};

// Reads a manifest: columns input and report_dir (or out) are required; joint_id, site, date,
// marker_mm, marker_sizes ("ID:MM ID:MM ...", as --marker-size), assume_length_mm, intrinsics,
// threshold, mode are optional and override `defaults`.
// Relative paths are taken from the manifest's folder. A line that cannot be run (wrong number of
// fields, a bad value, a report_dir used by an earlier line) is kept with its `error`, naming the
// file and line, so that the other joints still run. Throws InputError for problems of the whole
// file: missing, unreadable, a bad header, no joints.
[[nodiscard]] std::vector<ManifestRow> ReadManifest(const std::filesystem::path& csv,
                                                    const InspectOptions& defaults);

// One joint of a batch: its result, or the error that stopped it.
struct BatchOutcome {
  int line = 0;  // in the manifest
  std::string joint_id;
  std::filesystem::path input;
  std::optional<InspectResult> result;
  std::string error;  // empty when it succeeded
};

// Runs every row of a manifest, carrying on past joints that fail (a row with an `error` fails
// with it, without running). `on_start` and `on_done`
// (each may be empty) are called before and after each joint with its index in `rows`.
std::vector<BatchOutcome> RunBatch(
    const std::vector<ManifestRow>& rows,
    const std::function<void(size_t index, const ManifestRow& row)>& on_start = {},
    const std::function<void(size_t index, const BatchOutcome& outcome)>& on_done = {});

}  // namespace jointdq::pipeline
