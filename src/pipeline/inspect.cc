#include "pipeline/inspect.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <system_error>

#include "core/allocator.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/folder_lock.h"
#include "history/history.h"
#include "io/mesh_io.h"
#include "pipeline/joint_window.h"
#include "pipeline/report_json.h"
#include "pipeline/stage_runner.h"
#include "quantify/quantify.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/frames.h"
#include "reconstruct/plan_fusion.h"
#include "reconstruct/reconstruct.h"
#include "report/glb.h"
#include "report/report_html.h"
#include "report/top_view.h"
#include "segment/model_file.h"
#include "segment/segment_images.h"

namespace fs = std::filesystem;

namespace jointdq::pipeline {
namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The report folder must be new, empty, or an earlier jointdq report folder: never a folder of
// the user's own files that a run would mix outputs into.
void PrepareReportDir(const fs::path& dir, const fs::path& input) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw FileError(dir, "is a file, not a folder; give a folder for the report");
  }
  const fs::path in_abs = fs::weakly_canonical(input, ec);
  const fs::path dir_abs = fs::weakly_canonical(dir, ec);
  if (in_abs == dir_abs) {
    throw InputError("--out " + dir.string() + " is the input folder; give a separate folder");
  }
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec) && !fs::exists(dir / kStateDir, ec)) {
    throw FileError(dir,
                    "is not empty and holds no earlier jointdq report; give a new or empty "
                    "folder so no files of yours are overwritten");
  }
  fs::create_directories(dir / kStateDir, ec);
  if (ec) throw FileError(dir, "cannot create the report folder: " + ec.message());
}

// A few colour-masked frames, evenly spread, as JPEGs at most 960 px wide.
std::vector<report::ReportImage> SampleFrames(const std::vector<fs::path>& colored, int count) {
  std::vector<report::ReportImage> out;
  if (colored.empty()) return out;
  const int n = std::min<int>(count, static_cast<int>(colored.size()));
  for (int i = 0; i < n; ++i) {
    const size_t index = (colored.size() - 1) * (2 * i + 1) / (2 * n);
    cv::Mat image = cv::imread(colored[index].string(), cv::IMREAD_COLOR);
    if (image.empty()) continue;
    if (image.cols > 960) {
      cv::resize(image, image, cv::Size(), 960.0 / image.cols, 960.0 / image.cols, cv::INTER_AREA);
    }
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
    out.push_back(
        {colored[index].filename().string(), "image/jpeg", std::string(jpeg.begin(), jpeg.end())});
  }
  return out;
}

}  // namespace

void InspectOptions::Check() const {
  if (input.empty()) throw InputError("no input: give a video file or a folder of frames");
  std::error_code ec;
  if (!fs::exists(input, ec)) throw FileError(input, "no such video or folder");
  if (report_dir.empty()) throw InputError("--out: give the report folder");
  if (rule == quantify::DamageRule::kProbability) {
    throw InputError("--rule must be a colour rule (red or paper); use --mode probability");
  }
  if (marker_mm < 0 || assume_length_mm < 0) {
    throw InputError("--marker-mm and --assume-length-mm must be positive");
  }
  if (marker_mm > 0 && assume_length_mm > 0) {
    throw InputError("give either --marker-mm or --assume-length-mm, not both");
  }
  for (const auto& [id, mm] : marker_mm_by_id) {
    if (!(mm > 0)) throw InputError(fmt::format("--marker-size {}: the size must be positive", id));
  }
  if (!(marker_exclusion_scale >= 1.0) || marker_exclusion_scale > 5.0) {
    throw InputError("--marker-exclusion must be between 1 and 5");
  }
  if (!window_x_mm.empty()) {
    if (window_x_mm.size() != 2 || !std::isfinite(window_x_mm[0]) ||
        !std::isfinite(window_x_mm[1]) || !(window_x_mm[0] < window_x_mm[1])) {
      throw InputError("--window-x-mm takes two numbers FROM,TO (mm along the joint), FROM < TO");
    }
    if (whole_mesh) throw InputError("give either --window-x-mm or --whole-mesh, not both");
  }
  if (max_frames < 3) throw InputError("--max-frames must be at least 3");
  if (threads < 1) throw InputError("--threads must be at least 1");
  if (!joint_id.empty()) history::ValidateJointId(joint_id);
  if (!date.empty()) history::ValidateInspectionDate(date);
  if (!intrinsics.empty() && !fs::is_regular_file(intrinsics, ec)) {
    throw FileError(intrinsics, "no such intrinsics file");
  }
  if (!model.empty() && !fs::is_regular_file(model, ec)) throw FileError(model, "no such model");
  predict.Check();
  BuildQuantifyOptions(*this, JdiMode::kRed).Check();
  severity.Check();
}

quantify::QuantifyOptions BuildQuantifyOptions(const InspectOptions& o, JdiMode which,
                                               const reconstruct::ReconstructResult* recon,
                                               const JointWindow* window) {
  quantify::QuantifyOptions q;
  q.threshold = o.threshold;
  q.rule = which == JdiMode::kProbability ? quantify::DamageRule::kProbability : o.rule;
  q.min_probability = o.min_probability;
  q.length_mm = o.length_mm;
  q.dmax_mm = o.dmax_mm;
  q.accept_below_percent = o.accept_below_percent;
  if (which == JdiMode::kRed) {
    for (int t = 150; t <= 250; t += 5) q.sweep_thresholds.push_back(t);
  }
  if (!recon) {
    q.grow_depth_mm = o.grow_depth_mm;
    return q;
  }
  for (const reconstruct::ReconstructedMarker& m : recon->markers) {
    std::array<Eigen::Vector2d, 4> quad;
    for (int c = 0; c < 4; ++c) quad[c] = m.corners_world[c].head<2>();
    q.excluded_quads.push_back(quantify::ScaleQuad(quad, o.marker_exclusion_scale));
  }
  if (o.exclude_groove) q.groove_width_mm = recon->groove_width_mm;
  if (window) {
    q.window_x_from = window->x_from_mm;
    q.window_x_to = window->x_to_mm;
  }
  // Growth needs the groove's width: without it the groove, a depression along the whole
  // joint, would carry the damage along it.
  if (q.groove_width_mm > 0) q.grow_depth_mm = o.grow_depth_mm;
  return q;
}

namespace {

// A run that fails before any stage finished leaves no empty folder behind that it created.
struct RemoveNewDirIfNothingDone {
  fs::path dir, stages_file;
  bool armed;
  ~RemoveNewDirIfNothingDone() {
    std::error_code ec;
    if (armed && !fs::exists(stages_file, ec)) fs::remove_all(dir, ec);
  }
};

// Stages 1-3 (frames, segment, reconstruct), reused when finished with the same inputs.
struct Prepared {
  std::vector<fs::path> frames;
  reconstruct::OrientedFrames oriented;  // the frames and how each was oriented
  reconstruct::ReconstructResult recon;
  // Seconds the segmentation ran beside the reconstruction (0 when one ran after the other).
  double segment_beside_reconstruct_s = 0;
};

Prepared RunCachedStages(const InspectOptions& o, const fs::path& model,
                         segment::LoadedModel loaded_model, StageRunner& stages) {
  const fs::path dir = o.report_dir;
  std::error_code ec;
  Prepared p;
  // 1. Frames: a video's keyframes, or a folder of frames as given.
  const bool from_video = !fs::is_directory(o.input, ec);
  nlohmann::json key = {{"jointdq_version", JOINTDQ_VERSION},
                        {"input", FileStamp(o.input)},
                        {"max_frames", o.max_frames}};
  const fs::path frames_dir = from_video ? dir / "frames" : o.input;
  if (from_video) {
    const bool reused =
        stages.RunCached({"frames", key, {frames_dir}, {}, [&] {
                            reconstruct::VideoKeyframeOptions vk;
                            vk.max_keyframes = o.max_frames;
                            p.frames = reconstruct::ExtractVideoKeyframes(o.input, frames_dir, vk);
                            return StageOutcome{fmt::format("{} keyframes", p.frames.size())};
                          }});
    if (reused) p.frames = reconstruct::ListImages(frames_dir);
    p.oriented = reconstruct::VideoOrientedFrames(o.input, p.frames);
  } else {
    // Photos held either way up: every frame brought to one orientation (turned copies in
    // dir/frames when any must be), and segmented and reconstructed in it.
    stages.RunAlways("frames", [&] {
      p.oriented =
          reconstruct::OrientFrames(reconstruct::ListImages(frames_dir), dir / "frames", o.threads);
      p.frames = p.oriented.frames;
      int turned = 0;
      for (const auto& f : p.oriented.orientation) turned += f.rewritten ? 1 : 0;
      return turned == 0 ? fmt::format("{} frames", p.frames.size())
                         : fmt::format("{} frames, turned to one orientation", p.frames.size());
    });
  }
  if (p.frames.size() < 3) {
    throw InputError(
        fmt::format("{}: {} frames; at least 3 are needed", o.input.string(), p.frames.size()));
  }
  // A folder given as input is the frame folder: its stamp is already in the key.
  key["frames"] = from_video ? FileStamp(frames_dir) : key["input"];

  // 2. Segment: masks, colour-masked frames, probability maps.
  key["model"] = FileStamp(model);
  key["predict"] = {{"working_size", o.predict.working_size},
                    {"flip_average", o.predict.flip_average}};
  if (!o.predict.also_sizes.empty()) key["predict"]["also_sizes"] = o.predict.also_sizes;
  if (const PixelTurn t = p.oriented.sensor_turn; !t.Identity()) {
    key["predict"]["model_turn"] = {{"cw_degrees", t.cw_degrees}, {"mirrored", t.mirrored}};
  }
  // Run quiet when beside the reconstruction: one progress line at a time.
  bool segment_quiet = o.quiet;
  const CachedStage segment_stage{
      "segment", key, {dir / "masks", dir / "colored", dir / "probability"}, {}, [&] {
        segment::SegmentOptions so;
        so.model = model;
        so.out_dir = dir;
        so.threads = o.threads;
        so.quiet = segment_quiet;
        so.predict = o.predict;
        // The model sees every frame as the camera stored it.
        so.model_turn = p.oriented.sensor_turn.Inverse();
        const segment::SegmentSummary s =
            segment::SegmentImages(p.frames, so, std::move(loaded_model));
        ReturnFreedMemory();  // the network's buffers: the 3D stage needs others
        return StageOutcome{fmt::format("{:.2f} s per frame", s.seconds_per_image),
                            {{"seconds_per_image", s.seconds_per_image},
                             {"mean_damage_fraction", s.mean_damage_fraction}}};
      }};

  // 3. Reconstruct: the metric mesh in the slab frame.
  nlohmann::json by_id = nlohmann::json::object();
  for (const auto& [id, mm] : o.marker_mm_by_id) by_id[std::to_string(id)] = mm;
  key["scale"] = {{"marker_mm", o.marker_mm},
                  {"marker_mm_by_id", by_id},
                  {"assume_length_mm", o.assume_length_mm}};
  key["intrinsics"] = o.intrinsics.empty() ? nlohmann::json() : FileStamp(o.intrinsics);
  const fs::path recon_dir = dir / "reconstruction";
  std::optional<reconstruct::ReconstructResult> ran;
  // Set when the segmentation runs beside the reconstruction.
  StageRunner::Started* segmenting = nullptr;
  std::chrono::steady_clock::time_point reconstruct_start;
  const CachedStage reconstruct_stage{
      "reconstruct", key, {recon_dir}, {recon_dir / "mesh.ply"}, [&] {
        reconstruct::ReconstructOptions ro;
        // The input as given: a video's keyframes are matched in their order, as `jointdq
        // reconstruct VIDEO` matches them, and a folder's photos (up to 30) all with all.
        ro.input = o.input;
        ro.oriented_frames = p.oriented;
        ro.out_dir = recon_dir;
        ro.marker_mm = o.marker_mm;
        ro.marker_mm_by_id = o.marker_mm_by_id;
        ro.assume_length_mm = o.assume_length_mm;
        if (!o.intrinsics.empty()) ro.intrinsics = reconstruct::ReadIntrinsicsFile(o.intrinsics);
        ro.colors_dir = dir / "colored";
        ro.probability_dir = dir / "probability";
        if (segmenting) {
          ro.await_colors = [&] {
            stages.Finish(*segmenting, reconstruct_start, &p.segment_beside_reconstruct_s);
          };
        }
        ro.threads = o.threads;
        ro.quiet = o.quiet;
        ro.require_metric = true;  // no JDI without mm: refused before the dense surface
        try {
          ran = reconstruct::RunReconstruct(ro);
        } catch (const reconstruct::NoMetricScale& e) {
          throw InputError(o.input.string() + ": " + e.what());
        }
        if (ran->mesh_faces == 0) {
          throw InputError(o.input.string() + ": the reconstruction produced no surface mesh");
        }
        return StageOutcome{fmt::format("{} of {} frames registered, {} faces",
                                        ran->frames_registered, ran->frames_in, ran->mesh_faces),
                            {{"steps", nlohmann::json(ran->seconds)},
                             {"segment_beside_s", p.segment_beside_reconstruct_s}}};
      }};
  bool reused = false;
  if (o.threads >= 2 && !stages.WouldReuse(segment_stage) &&
      !stages.WouldReuse(reconstruct_stage)) {
    // Both run: the segmentation on threads of its own beside the structure from motion, whose
    // bundle adjustment leaves a core idle; the reconstruction waits for it before it reads the
    // colour-masked frames and probability maps. The outputs are those of one after the other.
    // On one thread there is no idle core to fill: one after the other.
    segment_quiet = true;
    StageRunner::Started segment = stages.Start(segment_stage);
    segmenting = &segment;
    reconstruct_start = std::chrono::steady_clock::now();
    try {
      reused = stages.RunCached(reconstruct_stage);
    } catch (...) {
      // As one after the other: the segmentation's own failure comes first; when it succeeded
      // it is recorded (a re-run reuses it) before the reconstruction's error is reported.
      stages.Finish(segment, reconstruct_start, &p.segment_beside_reconstruct_s);
      throw;
    }
    stages.Finish(segment, reconstruct_start, &p.segment_beside_reconstruct_s);
  } else {
    stages.RunCached(segment_stage);
    reused = stages.RunCached(reconstruct_stage);
  }
  p.recon = reused ? reconstruct::ReadReconstructResult(recon_dir) : std::move(*ran);
  return p;
}

JdiFigures Figures(const quantify::QuantifyResult& r) {
  return {r.jdi_percent, r.damage_area_mm2, r.acceptable};
}

// Stage 4: both JDIs, the threshold sweep, the spalls of the deciding one.
struct Quantified {
  ColoredMesh mesh;
  JointWindow window;
  quantify::QuantifyOptions options;  // of the red JDI
  quantify::QuantifyResult red;
  std::optional<quantify::QuantifyResult> fused;
  // The plan view of the damage (the colour-masked frames fused on the slab plane), and the
  // red rule at the same threshold decided the other way than InspectOptions::decide_on_plan
  // says: on the plan when the vertices decide, on the vertices when the plan does.
  std::unique_ptr<const PlanMap> plan;
  quantify::QuantifyResult other;
  quantify::SpallSummary spalls;
  [[nodiscard]] const quantify::QuantifyResult& Deciding(JdiMode mode) const {
    return mode == JdiMode::kProbability ? *fused : red;
  }
};

Quantified QuantifyJoint(const InspectOptions& o, const reconstruct::ReconstructResult& recon,
                         const fs::path& mesh_path) {
  Quantified q;
  q.mesh = ReadMesh(mesh_path);
  // The stretch of joint measured.
  if (!o.window_x_mm.empty()) {
    q.window = {o.window_x_mm[0], o.window_x_mm[1], "option"};
  } else if (!o.whole_mesh) {
    q.window = ChooseJointWindow(recon, o.length_mm);
  }
  // Over the window (and a cell or two beyond it): no face outside it is damage. The
  // probability maps only when the plan decides the fused JDI too (half the pictures to read).
  q.plan = std::make_unique<const PlanMap>(reconstruct::FuseReconstructionPlan(
      recon, o.report_dir / "colored", o.decide_on_plan ? o.report_dir / "probability" : fs::path(),
      q.mesh, o.threads, q.window.x_from_mm - 1, q.window.x_to_mm + 1));
  const quantify::QuantifyOptions by_vertices =
      BuildQuantifyOptions(o, JdiMode::kRed, &recon, &q.window);
  const quantify::QuantifyOptions by_plan = quantify::DecidedOnPlan(by_vertices, q.plan.get());
  q.options = o.decide_on_plan ? by_plan : by_vertices;
  q.red = quantify::Quantify(q.mesh, q.options);
  q.other = quantify::Quantify(q.mesh, o.decide_on_plan ? by_vertices : by_plan);
  if (!q.mesh.damage.empty() && (!o.decide_on_plan || !q.plan->damage.empty())) {
    const quantify::QuantifyOptions fused =
        BuildQuantifyOptions(o, JdiMode::kProbability, &recon, &q.window);
    q.fused = quantify::Quantify(
        q.mesh, o.decide_on_plan ? quantify::DecidedOnPlan(fused, q.plan.get()) : fused);
  } else if (o.mode == JdiMode::kProbability) {
    throw InputError("--mode probability: the mesh has no fused damage probability");
  }
  q.spalls = quantify::MeasureSpalls(q.mesh, q.Deciding(o.mode).regions, o.severity,
                                     q.options.groove_width_mm, q.options.groove_min_depth_mm,
                                     q.options.groove_rim_mm);
  return q;
}

// Stage 5's pictures and meshes: mesh_damage.ply, mesh.glb, top_view.png; returns what
// report.html embeds.
report::ReportAssets WriteReportFiles(const fs::path& dir, const Quantified& q, JdiMode mode,
                                      const std::vector<fs::path>& frames) {
  const quantify::QuantifyResult& decides = q.Deciding(mode);
  const ColoredMesh green = quantify::PaintDamageGreen(q.mesh, decides.face_is_damage);
  WriteMesh(dir / "mesh_damage.ply", green);
  report::WriteGlb(dir / "mesh.glb", green);
  const cv::Mat top = report::RenderTopView(q.mesh, decides.face_is_damage, 4.0, q.window.x_from_mm,
                                            q.window.x_to_mm);
  const std::string top_png = report::EncodePng(top);
  WriteFileAtomically(dir / "top_view.png", [&](std::ostream& out) {
    out.write(top_png.data(), static_cast<std::streamsize>(top_png.size()));
  });
  report::ReportAssets assets;
  assets.viewer_glb = report::MeshToGlb(report::SimplifyForViewer(green, report::kViewerMaxFaces));
  assets.top_view = {"Top view: damage in green", "image/png", top_png};
  std::vector<fs::path> colored;
  std::error_code ec;
  for (const fs::path& f : frames) {
    const fs::path c = dir / "colored" / (f.stem().string() + ".png");
    if (fs::exists(c, ec)) colored.push_back(c);
  }
  assets.frames = SampleFrames(colored, 4);
  return assets;
}

std::vector<std::string> ReportWarnings(const reconstruct::ReconstructResult& recon) {
  std::vector<std::string> warnings = recon.warnings;
  if (recon.scale_source == "assumed-length") {
    warnings.push_back(
        "the scale comes from --assume-length-mm, not from markers: areas are only as "
        "accurate as that length");
  }
  return warnings;
}

}  // namespace

std::optional<std::string> WindowCoverageWarning(const JointWindow& window,
                                                 const quantify::QuantifyResult& decides,
                                                 double dmax_mm) {
  if (!std::isfinite(window.x_from_mm) || !std::isfinite(window.x_to_mm)) return std::nullopt;
  const double length = window.x_to_mm - window.x_from_mm;
  const double covered = decides.window_covered_mm;
  if (!(length > 0) || covered >= kMinWindowCoverage * length) return std::nullopt;
  std::string over_covered = "nothing of it was reconstructed";
  if (covered >= 1) {
    over_covered =
        fmt::format("over the {:.0f} mm that were reconstructed it would be {:.2f} %", covered,
                    quantify::JdiPercent(decides.damage_area_mm2, covered, dmax_mm));
  }
  return fmt::format(
      "the surface reconstructed along the joint covers only {:.0f} mm of the {:.0f} mm measured "
      "(x {:.0f} to {:.0f} mm): damage on the rest was not seen, and the JDI, which divides by "
      "L = {:.0f} mm, reads low ({}). Film the whole stretch again in one pass, from 100 mm "
      "before it to 100 mm beyond it, or give the length filmed with --length-mm",
      covered, length, window.x_from_mm, window.x_to_mm, length, over_covered);
}

std::optional<std::string> SurfaceFaultWarning(const quantify::QuantifyResult& decides,
                                               double length_mm, double dmax_mm) {
  double area = 0, planimetric = 0, steepest = 0;
  int count = 0;
  for (const quantify::DamageRegion& r : decides.regions) {
    if (!(r.area_mm2 > kMaxSurfacePerPlanArea * r.planimetric_area_mm2)) continue;
    area += r.area_mm2;
    planimetric += r.planimetric_area_mm2;
    steepest =
        std::max(steepest, r.planimetric_area_mm2 > 0 ? r.area_mm2 / r.planimetric_area_mm2
                                                      : std::numeric_limits<double>::infinity());
    ++count;
  }
  if (count == 0 || quantify::JdiPercent(area, length_mm, dmax_mm) < kMinFaultJdiPoints ||
      area < kMinFaultShare * decides.damage_area_mm2) {
    return std::nullopt;
  }
  const bool one = count == 1;
  // A region of vertical faces only has no area seen from above.
  const std::string most = std::isfinite(steepest) ? fmt::format("up to {:.1f} times", steepest)
                                                   : std::string("some standing vertical");
  return fmt::format(
      "{} damaged region{} measure{} more than {:.0f} times {} area seen from above ({}), "
      "which spalls rarely do (1.2-3 times on the validation joints): most often "
      "it is the 3D surface built wrong, with walls or relief that are not there, where few "
      "frames saw it or they disagree. {:.0f} of the {:.0f} mm2 that the JDI of {:.2f} % counts "
      "lie in {} ({:.0f} mm2 seen from above), so the JDI may not be reliable. Look at {} in the "
      "3D view; unless the slab has pits that deep there, film the joint again in one straight, "
      "slow pass along it, 300-500 mm above the slab, so that each part of it is in many frames",
      count, one ? "" : "s", one ? "s" : "", kMaxSurfacePerPlanArea, one ? "its" : "their", most,
      area, decides.damage_area_mm2, decides.jdi_percent, one ? "it" : "them", planimetric,
      one ? "it" : "them");
}

namespace {

void RecordInHistory(history::HistoryDb& history, const InspectOptions& o, InspectResult& result) {
  history::Inspection insp;
  insp.joint_id = o.joint_id;
  insp.site = o.site;
  insp.date = result.date;
  insp.report_dir = fs::absolute(o.report_dir).lexically_normal().string();
  insp.input = fs::absolute(o.input).lexically_normal().string();
  insp.jdi_percent = result.decided.jdi_percent;
  insp.damage_area_mm2 = result.decided.damage_area_mm2;
  insp.acceptable = result.decided.acceptable;
  insp.decided_by = JdiModeName(o.mode);
  insp.threshold = o.threshold;
  insp.spalls = static_cast<int>(result.spalls.size());
  for (const quantify::Spall& s : result.spalls)
    insp.max_depth_mm = std::max(insp.max_depth_mm, s.max_depth_mm);
  insp.report_json = result.report.dump();
  history.Record(insp);
  result.recorded_in_history = true;
  result.history_db = history.location().string();
}

}  // namespace

InspectResult RunInspection(const InspectOptions& o) {
  o.Check();
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path dir = o.report_dir;
  // A history database that cannot be written fails now, not after minutes of work.
  std::optional<history::HistoryDb> history;
  if (!o.joint_id.empty()) {
    history.emplace(history::HistoryDb::Open(
        o.history_db.empty() ? history::DefaultHistoryDbPath() : o.history_db,
        /*create=*/true));
  }
  // So does a model file that cannot be loaded, before the frames are extracted.
  const fs::path model = o.model.empty() ? segment::DefaultModelPath() : o.model;
  segment::LoadedModel loaded_model = segment::LoadModel(model);
  std::error_code dir_ec;
  const bool new_dir = !fs::exists(dir, dir_ec);
  PrepareReportDir(dir, o.input);
  // One run per report folder at a time; taken before anything is written or cleaned up, so a
  // refused second run touches nothing of the first's.
  const FolderLock lock = FolderLock::Acquire(dir / kStateDir / "lock", dir, "report folder");
  StageRunner stages(dir, o.force, o.quiet, 5);
  RemoveNewDirIfNothingDone cleanup{dir, stages.stages_file(), new_dir};

  const Prepared prepared = RunCachedStages(o, model, std::move(loaded_model), stages);
  const reconstruct::ReconstructResult& recon = prepared.recon;
  Quantified q;
  stages.RunAlways("quantify", [&] {
    q = QuantifyJoint(o, recon, dir / "reconstruction" / "mesh.ply");
    return fmt::format("JDI {:.2f} %", q.Deciding(o.mode).jdi_percent);
  });
  const quantify::QuantifyResult& decides = q.Deciding(o.mode);

  InspectResult result;
  result.input = fs::absolute(o.input).lexically_normal();
  result.joint_id = o.joint_id;
  result.site = o.site;
  result.date = o.date.empty() ? FormatUtcNow("%Y-%m-%d") : o.date;
  result.decided_by = o.mode;
  result.decided = Figures(decides);
  result.red = Figures(q.red);
  if (q.fused) result.fused = Figures(*q.fused);
  result.spalls = q.spalls.spalls;
  result.scale_source = recon.scale_source;
  result.scale_uncertainty_percent = 100.0 * recon.scale_relative_uncertainty;
  result.frames_used = static_cast<int>(prepared.frames.size());
  result.frames_registered = recon.frames_registered;
  result.warnings = ReportWarnings(recon);
  if (const auto w = WindowCoverageWarning(q.window, decides, o.dmax_mm)) {
    result.warnings.push_back(*w);
  }
  if (const auto w = SurfaceFaultWarning(decides, o.length_mm, o.dmax_mm)) {
    result.warnings.push_back(*w);
  }
  result.stages_reused = stages.reused();

  // 5. Report: pictures, meshes, report.json, report.html. report.json is written last so its
  // presence means the whole report is there.
  stages.RunAlways("report", [&] {
    const auto t0 = std::chrono::steady_clock::now();
    stages.RemoveReport();
    const report::ReportAssets assets = WriteReportFiles(dir, q, o.mode, prepared.frames);
    for (const char* stage : {"frames", "segment", "reconstruct", "quantify"}) {
      result.timings_s[stage] = stages.Seconds(stage);
    }
    ReportInputs in;
    in.options = &o;
    in.quantify = &q.options;
    in.red = &q.red;
    in.fused = q.fused ? &*q.fused : nullptr;
    in.other = &q.other;
    in.decided_on_plan = o.decide_on_plan;
    in.spalls = &q.spalls;
    in.window = &q.window;
    in.recon = &recon;
    in.mesh = &q.mesh;
    in.frames_used = result.frames_used;
    in.stages_reused = result.stages_reused;
    in.timings_s = result.timings_s;
    in.segment_extra = stages.Extra("segment");
    in.reconstruct_extra = stages.Extra("reconstruct");
    in.date = result.date;
    in.warnings = result.warnings;
    result.report = BuildReportJson(in);
    // "total" is what the report cost, reused stages at the time they took when they ran; the
    // wall time of this invocation alone is run_wall_s.
    result.timings_s["report"] = Since(t0);
    // The segmentation's time beside the reconstruction is counted once.
    const nlohmann::json recon_extra = stages.Extra("reconstruct");
    const auto beside = recon_extra.find("segment_beside_s");
    result.segment_beside_reconstruct_s =
        beside != recon_extra.end() && beside->is_number() ? beside->get<double>() : 0;
    double total = -result.segment_beside_reconstruct_s;
    for (const auto& [stage, seconds] : result.timings_s) total += seconds;
    result.timings_s["total"] = total;
    result.run_wall_s = Since(t_start);
    result.report["timings_s"]["report"] = result.timings_s["report"];
    result.report["timings_s"]["total"] = total;
    result.report["run_wall_s"] = result.run_wall_s;
    result.report["run_peak_memory_mb"] = PeakResidentMegabytes();
    result.report_html = dir / "report.html";
    result.report_json = dir / "report.json";
    report::WriteReportHtml(result.report_html, result.report, assets);
    WriteTextFileAtomically(result.report_json, result.report.dump(2) + "\n");
    return std::string();
  });

  if (history) RecordInHistory(*history, o, result);
  cleanup.armed = false;
  return result;
}

std::vector<BatchOutcome> RunBatch(
    const std::vector<ManifestRow>& rows,
    const std::function<void(size_t index, const ManifestRow& row)>& on_start,
    const std::function<void(size_t index, const BatchOutcome& outcome)>& on_done) {
  std::vector<BatchOutcome> outcomes;
  for (size_t i = 0; i < rows.size(); ++i) {
    const ManifestRow& row = rows[i];
    BatchOutcome out;
    out.line = row.line;
    out.joint_id = row.options.joint_id;
    out.input = row.options.input;
    if (on_start) on_start(i, row);
    try {
      if (!row.error.empty()) throw InputError(row.error);
      out.result = RunInspection(row.options);
    } catch (const InputError& e) {
      out.error = e.what();
    } catch (const std::exception& e) {
      out.error = std::string("internal error: ") + e.what();
    }
    if (on_done) on_done(i, out);
    outcomes.push_back(std::move(out));
  }
  return outcomes;
}

}  // namespace jointdq::pipeline
