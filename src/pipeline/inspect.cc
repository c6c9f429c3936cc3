#include "pipeline/inspect.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/file_digest.h"
#include "history/history.h"
#include "io/mesh_io.h"
#include "pipeline/joint_window.h"
#include "pipeline/report_json.h"
#include "quantify/quantify.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/frames.h"
#include "reconstruct/reconstruct.h"
#include "report/glb.h"
#include "report/report_html.h"
#include "report/top_view.h"
#include "segment/model_file.h"
#include "segment/segment_images.h"

namespace fs = std::filesystem;

namespace jointdq::pipeline {
namespace {

constexpr const char* kStateDir = ".jointdq";
constexpr const char* kStagesFile = "stages.json";

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// What a finished stage depended on: a file's size and the digest of its contents, or for a
// folder of frames each image's name, size and digest. An edited or replaced input re-runs the
// stages after it; the same files moved, copied or touched do not (nor does a report folder
// moved with its frames).
nlohmann::json FileStamp(const fs::path& p) {
  std::error_code ec;
  auto file = [&](const fs::path& f) {
    const std::optional<std::string> digest = FileDigest(f);
    return nlohmann::json{{"bytes", fs::file_size(f, ec)},
                          {"digest", digest ? nlohmann::json(*digest) : nlohmann::json()}};
  };
  if (fs::is_regular_file(p, ec)) return file(p);
  nlohmann::json j = nlohmann::json::object();
  if (fs::is_directory(p, ec)) {
    nlohmann::json files = nlohmann::json::array();
    for (const fs::path& f : reconstruct::ListImages(p)) {
      nlohmann::json one = file(f);
      one["name"] = f.filename().string();
      files.push_back(std::move(one));
    }
    j["files"] = std::move(files);
  }
  return j;
}

class StageState {
 public:
  StageState(fs::path dir, bool force) : path_(dir / kStateDir / kStagesFile) {
    std::error_code ec;
    if (!force && fs::exists(path_, ec)) {
      try {
        state_ = nlohmann::json::parse(std::ifstream(path_));
      } catch (const std::exception&) {
        state_ = nlohmann::json::object();  // unreadable: every stage re-runs
      }
    }
    if (!state_.is_object()) state_ = nlohmann::json::object();
  }

  // The stage finished earlier with exactly `key`.
  bool Done(const std::string& stage, const nlohmann::json& key) const {
    return state_.contains(stage) && state_[stage].value("key", nlohmann::json()) == key;
  }
  double Seconds(const std::string& stage) const {
    return state_.contains(stage) ? state_[stage].value("seconds", 0.0) : 0.0;
  }
  nlohmann::json Extra(const std::string& stage) const {
    return state_.contains(stage) ? state_[stage].value("extra", nlohmann::json::object())
                                  : nlohmann::json::object();
  }
  void Invalidate(const std::string& stage) {
    if (state_.erase(stage) > 0) Save();
  }
  void Finish(const std::string& stage, const nlohmann::json& key, double seconds,
              nlohmann::json extra = nlohmann::json::object()) {
    state_[stage] = {{"key", key}, {"seconds", seconds}, {"extra", std::move(extra)}};
    Save();
  }

 private:
  void Save() {
    std::error_code ec;
    fs::create_directories(path_.parent_path(), ec);
    WriteTextFileAtomically(path_, state_.dump(1) + "\n");
  }
  fs::path path_;
  nlohmann::json state_;
};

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
std::vector<ReportImage> SampleFrames(const std::vector<fs::path>& colored, int count) {
  std::vector<ReportImage> out;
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

class StageDisplay {
 public:
  StageDisplay(bool quiet, int total) : quiet_(quiet), total_(total) {}
  void Begin(const std::string& name) {
    ++index_;
    name_ = name;
    if (!quiet_) fmt::print(stderr, "[{}/{}] {}...\n", index_, total_, name);
  }
  void End(double seconds, const std::string& note = "") {
    if (!quiet_) {
      fmt::print(stderr, "[{}/{}] {} {}{}\n", index_, total_, name_, note.empty() ? "done" : note,
                 fmt::format(" ({:.1f} s)", seconds));
    }
  }

 private:
  bool quiet_;
  int total_;
  int index_ = 0;
  std::string name_;
};

}  // namespace

void InspectOptions::Check() const {
  if (input.empty()) throw InputError("no input: give a video file or a folder of frames");
  std::error_code ec;
  if (!fs::exists(input, ec)) throw FileError(input, "no such video or folder");
  if (report_dir.empty()) throw InputError("--out: give the report folder");
  if (mode != "red" && mode != "probability") {
    throw InputError("--mode must be 'red' or 'probability' (got '" + mode + "')");
  }
  if (rule == DamageRule::kProbability) {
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
  if (!joint_id.empty()) ValidateJointId(joint_id);
  if (!date.empty()) ValidateInspectionDate(date);
  if (!intrinsics.empty() && !fs::is_regular_file(intrinsics, ec)) {
    throw FileError(intrinsics, "no such intrinsics file");
  }
  if (!model.empty() && !fs::is_regular_file(model, ec)) throw FileError(model, "no such model");
  predict.Check();
  QuantifyOptions q;
  q.threshold = threshold;
  q.length_mm = length_mm;
  q.dmax_mm = dmax_mm;
  q.accept_below_percent = accept_below_percent;
  q.min_probability = min_probability;
  q.grow_depth_mm = grow_depth_mm;
  q.Check();
  severity.Check();
}

InspectResult RunInspection(const InspectOptions& o) {
  o.Check();
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path dir = o.report_dir;
  // A history database that cannot be written fails now, not after minutes of work.
  std::optional<HistoryDb> history;
  if (!o.joint_id.empty()) {
    history.emplace(HistoryDb::Open(o.history_db.empty() ? DefaultHistoryDbPath() : o.history_db,
                                    /*create=*/true));
  }
  // So does a model file that cannot be loaded, before the frames are extracted.
  const fs::path model = o.model.empty() ? segment::DefaultModelPath() : o.model;
  segment::LoadedModel loaded_model = segment::LoadModel(model);
  std::error_code dir_ec;
  const bool new_dir = !fs::exists(dir, dir_ec);
  PrepareReportDir(dir, o.input);
  // A run that fails before any stage finished leaves no empty folder behind that it created.
  struct RemoveNewDirIfNothingDone {
    fs::path dir, stages_file;
    bool armed;
    ~RemoveNewDirIfNothingDone() {
      std::error_code ec;
      if (armed && !fs::exists(stages_file, ec)) fs::remove_all(dir, ec);
    }
  } cleanup{dir, dir / kStateDir / kStagesFile, new_dir};
  StageState state(dir, o.force);
  StageDisplay display(o.quiet, 5);
  InspectResult result;
  std::map<std::string, double> timings;
  auto remove_report = [&] {
    // A stage re-runs: the earlier report no longer matches what the folder will hold.
    std::error_code ec;
    fs::remove(dir / "report.json", ec);
    fs::remove(dir / "report.html", ec);
  };

  // 1. Frames.
  display.Begin("frames");
  auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  const bool from_video = !fs::is_directory(o.input, ec);
  nlohmann::json key = {{"jointdq_version", JOINTDQ_VERSION},
                        {"input", FileStamp(o.input)},
                        {"max_frames", o.max_frames}};
  std::vector<fs::path> frames;
  const fs::path frames_dir = from_video ? dir / "frames" : o.input;
  if (from_video) {
    if (state.Done("frames", key)) {
      frames = reconstruct::ListImages(frames_dir);
      result.stages_reused.push_back("frames");
      display.End(0, "reused");
    } else {
      remove_report();
      state.Invalidate("frames");
      fs::remove_all(frames_dir, ec);
      reconstruct::VideoKeyframeOptions vk;
      vk.max_keyframes = o.max_frames;
      frames = reconstruct::ExtractVideoKeyframes(o.input, frames_dir, vk);
      state.Finish("frames", key, Since(t0));
      display.End(Since(t0), fmt::format("{} keyframes", frames.size()));
    }
  } else {
    frames = reconstruct::ListImages(frames_dir);
    display.End(Since(t0), fmt::format("{} frames", frames.size()));
  }
  timings["frames"] = state.Seconds("frames");
  if (frames.size() < 3) {
    throw InputError(
        fmt::format("{}: {} frames; at least 3 are needed", o.input.string(), frames.size()));
  }
  // A folder given as input is the frame folder: its stamp is already in the key.
  key["frames"] = from_video ? FileStamp(frames_dir) : key["input"];

  // 2. Segment.
  display.Begin("segment");
  t0 = std::chrono::steady_clock::now();
  key["model"] = FileStamp(model);
  key["predict"] = {{"working_size", o.predict.working_size},
                    {"flip_average", o.predict.flip_average}};
  if (!o.predict.also_sizes.empty()) key["predict"]["also_sizes"] = o.predict.also_sizes;
  if (state.Done("segment", key)) {
    result.stages_reused.push_back("segment");
    display.End(0, "reused");
  } else {
    remove_report();
    state.Invalidate("segment");
    for (const char* sub : {"masks", "colored", "probability"}) fs::remove_all(dir / sub, ec);
    segment::SegmentOptions so;
    so.model = model;
    so.out_dir = dir;
    so.threads = o.threads;
    so.quiet = o.quiet;
    so.predict = o.predict;
    const segment::SegmentSummary s = segment::SegmentImages(frames, so, std::move(loaded_model));
    state.Finish("segment", key, Since(t0),
                 {{"seconds_per_image", s.seconds_per_image},
                  {"mean_damage_fraction", s.mean_damage_fraction}});
    display.End(Since(t0), fmt::format("{:.2f} s per frame", s.seconds_per_image));
  }
  timings["segment"] = state.Seconds("segment");

  // 3. Reconstruct.
  display.Begin("reconstruct");
  t0 = std::chrono::steady_clock::now();
  nlohmann::json by_id = nlohmann::json::object();
  for (const auto& [id, mm] : o.marker_mm_by_id) by_id[std::to_string(id)] = mm;
  key["scale"] = {{"marker_mm", o.marker_mm},
                  {"marker_mm_by_id", by_id},
                  {"assume_length_mm", o.assume_length_mm}};
  key["intrinsics"] = o.intrinsics.empty() ? nlohmann::json() : FileStamp(o.intrinsics);
  const fs::path recon_dir = dir / "reconstruction";
  if (state.Done("reconstruct", key) && fs::exists(recon_dir / "mesh.ply", ec)) {
    result.stages_reused.push_back("reconstruct");
    display.End(0, "reused");
  } else {
    remove_report();
    state.Invalidate("reconstruct");
    fs::remove_all(recon_dir, ec);
    reconstruct::ReconstructOptions ro;
    ro.input = frames_dir;
    ro.out_dir = recon_dir;
    ro.marker_mm = o.marker_mm;
    ro.marker_mm_by_id = o.marker_mm_by_id;
    ro.assume_length_mm = o.assume_length_mm;
    if (!o.intrinsics.empty()) ro.intrinsics = reconstruct::ReadIntrinsicsFile(o.intrinsics);
    ro.colors_dir = dir / "colored";
    ro.probability_dir = dir / "probability";
    ro.threads = o.threads;
    ro.quiet = o.quiet;
    const reconstruct::ReconstructResult r = reconstruct::RunReconstruct(ro);
    if (r.mm_per_unit <= 0) {
      throw InputError(
          o.input.string() +
          ": no metric scale (no AprilTag markers of a known size were seen and no "
          "--assume-length-mm was given), so no JDI in mm2 can be measured; print markers "
          "beside the joint and give --marker-mm, or give --assume-length-mm");
    }
    if (r.mesh_faces == 0) {
      throw InputError(o.input.string() + ": the reconstruction produced no surface mesh");
    }
    nlohmann::json steps = r.seconds;
    state.Finish("reconstruct", key, Since(t0), {{"steps", steps}});
    display.End(Since(t0), fmt::format("{} of {} frames registered, {} faces", r.frames_registered,
                                       r.frames_in, r.mesh_faces));
  }
  timings["reconstruct"] = state.Seconds("reconstruct");
  const nlohmann::json recon = nlohmann::json::parse(std::ifstream(recon_dir / "recon.json"));

  // 4. Quantify: both JDIs, the sweep, spalls.
  display.Begin("quantify");
  t0 = std::chrono::steady_clock::now();
  const ColoredMesh mesh = ReadMesh(recon_dir / "mesh.ply");
  QuantifyOptions qo;
  qo.threshold = o.threshold;
  qo.rule = o.rule;
  qo.length_mm = o.length_mm;
  qo.dmax_mm = o.dmax_mm;
  qo.accept_below_percent = o.accept_below_percent;
  for (int t = 150; t <= 250; t += 5) qo.sweep_thresholds.push_back(t);
  for (const auto& m : recon.value("markers", nlohmann::json::array())) {
    std::array<Eigen::Vector2d, 4> quad;
    for (int c = 0; c < 4; ++c) {
      quad[c] = Eigen::Vector2d(m["corners_world"][c][0].get<double>(),
                                m["corners_world"][c][1].get<double>());
    }
    qo.excluded_quads.push_back(ScaleQuad(quad, o.marker_exclusion_scale));
  }
  if (o.exclude_groove) {
    qo.groove_width_mm =
        recon.value("alignment", nlohmann::json::object()).value("groove_width_mm", 0.0);
  }
  // The stretch of joint measured.
  JointWindow window;
  if (!o.window_x_mm.empty()) {
    window = {o.window_x_mm[0], o.window_x_mm[1], "option"};
  } else if (!o.whole_mesh) {
    std::error_code cams_ec;
    const fs::path cams_path = recon_dir / "cameras.json";
    const nlohmann::json cameras = fs::exists(cams_path, cams_ec)
                                       ? nlohmann::json::parse(std::ifstream(cams_path))
                                       : nlohmann::json::object();
    window = ChooseJointWindow(recon, cameras, o.length_mm);
  }
  qo.window_x_from = window.x_from_mm;
  qo.window_x_to = window.x_to_mm;
  // Growth needs the groove's width: without it the groove, a depression along the whole
  // joint, would carry the damage along it.
  if (qo.groove_width_mm > 0) qo.grow_depth_mm = o.grow_depth_mm;
  const QuantifyResult red = Quantify(mesh, qo);
  std::optional<QuantifyResult> fused;
  if (!mesh.damage.empty()) {
    QuantifyOptions po = qo;
    po.rule = DamageRule::kProbability;
    po.min_probability = o.min_probability;
    po.sweep_thresholds.clear();
    fused = Quantify(mesh, po);
  } else if (o.mode == "probability") {
    throw InputError("--mode probability: the mesh has no fused damage probability");
  }
  const QuantifyResult& decides = o.mode == "probability" ? *fused : red;
  const SpallSummary spalls = MeasureSpalls(mesh, decides.regions, o.severity, qo.groove_width_mm,
                                            qo.groove_min_depth_mm, qo.groove_rim_mm);
  timings["quantify"] = Since(t0);
  display.End(timings["quantify"], fmt::format("JDI {:.2f} %", decides.jdi_percent));

  // 5. Report: pictures, meshes, report.json, report.html. report.json is written last so its
  // presence means the whole report is there.
  display.Begin("report");
  t0 = std::chrono::steady_clock::now();
  remove_report();
  const ColoredMesh green = PaintDamageGreen(mesh, decides.face_is_damage);
  WriteMesh(dir / "mesh_damage.ply", green);
  WriteGlb(dir / "mesh.glb", green);
  const cv::Mat top =
      RenderTopView(mesh, decides.face_is_damage, 4.0, window.x_from_mm, window.x_to_mm);
  const std::string top_png = EncodePng(top);
  WriteFileAtomically(dir / "top_view.png", [&](std::ostream& out) {
    out.write(top_png.data(), static_cast<std::streamsize>(top_png.size()));
  });

  ReportInputs in;
  in.options = &o;
  in.quantify = &qo;
  in.red = &red;
  in.fused = fused ? &*fused : nullptr;
  in.spalls = &spalls;
  in.window = &window;
  in.recon = &recon;
  in.mesh = &mesh;
  in.frames_used = static_cast<int>(frames.size());
  in.stages_reused = result.stages_reused;
  in.timings_s = timings;
  in.segment_extra = state.Extra("segment");
  in.reconstruct_extra = state.Extra("reconstruct");
  in.date = o.date.empty() ? FormatUtcNow("%Y-%m-%d") : o.date;
  result.report = BuildReportJson(in);

  ReportAssets assets;
  assets.viewer_glb = MeshToGlb(SimplifyForViewer(green, kViewerMaxFaces));
  assets.top_view = {"Top view: damage in green", "image/png", top_png};
  std::vector<fs::path> colored;
  for (const fs::path& f : frames) {
    const fs::path c = dir / "colored" / (f.stem().string() + ".png");
    if (fs::exists(c, ec)) colored.push_back(c);
  }
  assets.frames = SampleFrames(colored, 4);
  timings["report"] = Since(t0);
  // "total" is what the report cost, reused stages at the time they took when they ran; the
  // wall time of this invocation alone is run_wall_s.
  double total = 0;
  for (const char* stage : {"frames", "segment", "reconstruct", "quantify", "report"}) {
    if (timings.contains(stage)) total += timings[stage];
  }
  timings["total"] = total;
  result.report["timings_s"]["report"] = timings["report"];
  result.report["timings_s"]["total"] = timings["total"];
  result.report["run_wall_s"] = Since(t_start);
  result.report_html = dir / "report.html";
  result.report_json = dir / "report.json";
  WriteReportHtml(result.report_html, result.report, assets);
  WriteTextFileAtomically(result.report_json, result.report.dump(2) + "\n");
  display.End(Since(t0));

  if (history) {
    Inspection insp;
    insp.joint_id = o.joint_id;
    insp.site = o.site;
    insp.date = in.date;
    insp.report_dir = fs::absolute(dir).lexically_normal().string();
    insp.input = fs::absolute(o.input).lexically_normal().string();
    insp.jdi_percent = decides.jdi_percent;
    insp.damage_area_mm2 = decides.damage_area_mm2;
    insp.acceptable = decides.acceptable;
    insp.decided_by = o.mode;
    insp.threshold = o.threshold;
    insp.spalls = static_cast<int>(spalls.spalls.size());
    for (const Spall& s : spalls.spalls)
      insp.max_depth_mm = std::max(insp.max_depth_mm, s.max_depth_mm);
    insp.report_json = result.report.dump();
    history->Record(insp);
    result.recorded_in_history = true;
    result.history_db = history->path();
  }
  cleanup.armed = false;
  return result;
}

}  // namespace jointdq::pipeline
