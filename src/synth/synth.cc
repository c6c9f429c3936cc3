#include "synth/synth.h"

#include "core/camera_json.h"

#include <omp.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <fmt/core.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/ply_writer.h"
#include "synth/annotations.h"
#include "synth/ground_truth.h"
#include "synth/random.h"
#include "synth/renderer.h"
#include "synth/video.h"

namespace jointdq::synth {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
constexpr double kDeg = std::numbers::pi / 180;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void CheckPositive(double v, const std::string& option) {
  if (!std::isfinite(v) || v <= 0) {
    throw InputError(option + " must be positive (got " + fmt::format("{:g}", v) + ")");
  }
}

// Heightfield spacing: about 1.5 ground pixels at the closest camera, 0.5 to 2 mm.
double AutoCell(const std::vector<Pose>& poses, const CameraIntrinsics& k) {
  double min_height = 1e30;
  for (const Pose& p : poses) min_height = std::min(min_height, CameraCenter(p).z());
  const double gsd = min_height / k.fx;
  return std::clamp(std::round(1.5 * gsd * 4) / 4, 0.5, 2.0);
}

Box2 DomainLimit() { return Box2{-900, -900, 1400, 900}; }

CameraEffects RandomEffects(Rng& rng, const SynthOptions& o) {
  CameraEffects e;
  e.white_balance_r = rng.Uniform(0.93, 1.07);
  e.white_balance_b = rng.Uniform(0.93, 1.07);
  e.vignetting = rng.Uniform(0.1, 0.4);
  e.optical_blur_px = rng.Uniform(0.4, 0.9) * std::max(0.5, o.width / 1920.0);
  e.noise = rng.Uniform(0.004, 0.018);
  e.jpeg_quality = o.jpeg_quality >= 0 ? o.jpeg_quality : rng.UniformInt(75, 95);
  e.noise_seed = rng.Seed64();
  return e;
}

// Motion blur from the camera's image-plane speed over a short exposure.
void SetMotionBlur(Rng& rng, const CameraIntrinsics& k, const Pose& a, const Pose& b,
                   double shutter, CameraEffects& e) {
  const Eigen::Vector3d ca = CameraCenter(a);
  const Eigen::Vector3d ground = ca - Eigen::Vector3d(0, 0, ca.z());  // below the camera
  const Eigen::Vector3d pa = a * ground, pb = b * ground;
  if (pa.z() <= 0 || pb.z() <= 0) return;
  const Eigen::Vector2d ua = k.Project(pa), ub = k.Project(pb);
  // Frames are video frames 1/30 s apart, but a short sweep's poses may lie far apart: cap
  // the implied hand speed at 0.4 m/s (13 mm per frame interval).
  const double moved_mm = (CameraCenter(b) - ca).norm();
  const double speed_scale = moved_mm > 13.0 ? 13.0 / moved_mm : 1.0;
  const Eigen::Vector2d du = (ub - ua) * shutter * speed_scale;
  e.motion_blur_px = du.norm() * rng.Uniform(0.7, 1.3);
  e.motion_angle_rad = std::atan2(du.y(), du.x());
}

json GroundTruthJson(const GroundTruth& t, const std::string& mesh) {
  json spalls = json::array();
  for (const SpallTruth& s : t.spalls) {
    spalls.push_back({{"area_mm2", s.area_mm2},
                      {"length_mm", s.length_mm},
                      {"width_mm", s.width_mm},
                      {"max_depth_mm", s.max_depth_mm}});
  }
  json j = {{"damage_area_mm2", t.damage_area_mm2},
            {"jdi_percent", t.jdi_percent},
            {"length_mm", t.length_mm},
            {"dmax_mm", t.dmax_mm}};
  if (!mesh.empty()) j["mesh"] = mesh;
  j["spalls"] = spalls;
  return j;
}

json MarkersJson(const SceneSpec& spec) {
  json markers = json::array();
  for (const MarkerSpec& m : spec.markers) {
    json corners = json::array();
    for (const Eigen::Vector3d& c : m.CornersWorld()) corners.push_back({c.x(), c.y(), c.z()});
    markers.push_back(
        {{"id", m.id}, {"family", m.family}, {"size_mm", m.size_mm}, {"corners_world", corners}});
  }
  return markers;
}

json SceneDetailsJson(const SceneSpec& spec) {
  const Lighting& l = spec.lighting;
  return {{"observed_x0_mm", spec.observed_x0_mm},
          {"groove_width_mm", spec.groove_width_mm},
          {"groove_depth_mm", spec.groove_depth_mm},
          {"sealant", spec.sealant},
          {"fault_mm", spec.fault_mm},
          {"cell_mm", spec.cell_mm},
          {"mesh_box_mm", {spec.mesh_box.x0, spec.mesh_box.y0, spec.mesh_box.x1, spec.mesh_box.y1}},
          {"lighting",
           {{"overcast", l.overcast},
            {"wet", l.wet},
            {"sun_direction", {l.sun_direction.x(), l.sun_direction.y(), l.sun_direction.z()}}}}};
}

std::vector<std::uint8_t> EncodePng(const std::uint8_t* data, int w, int h, int channels) {
  cv::Mat img(h, w, channels == 3 ? CV_8UC3 : CV_8U, const_cast<std::uint8_t*>(data));
  cv::Mat to_write = img;
  if (channels == 3) cv::cvtColor(img, to_write, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> buf;
  cv::imencode(".png", to_write, buf, {cv::IMWRITE_PNG_COMPRESSION, 3});
  return buf;
}

void WriteBytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  });
}

// A temporary sibling of the output folder; checks the output folder may be replaced.
fs::path PrepareOutput(const fs::path& out_dir) {
  std::error_code ec;
  const fs::path abs = fs::absolute(out_dir, ec);
  const fs::path parent = abs.parent_path();
  // The output folder is created with its parents, as `mkdir -p` would.
  fs::create_directories(parent, ec);
  if (!fs::is_directory(parent, ec)) {
    throw FileError(out_dir, "cannot write: cannot create folder '" + parent.string() + "'");
  }
  if (fs::exists(abs, ec)) {
    if (!fs::is_directory(abs, ec)) throw FileError(out_dir, "cannot write: it is a file");
    if (!fs::is_empty(abs, ec) && !fs::exists(abs / "scene.json", ec)) {
      throw FileError(out_dir,
                      "cannot write: the folder is not empty and is no earlier synth output");
    }
  }
  if (::access(parent.c_str(), W_OK) != 0) {
    throw FileError(out_dir, "cannot write: folder '" + parent.string() + "' is not writable");
  }
  fs::path tmp = abs;
  tmp += ".tmp-" + std::to_string(::getpid());
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp / "images", ec);
  if (!ec) fs::create_directories(tmp / "masks", ec);
  if (ec) throw FileError(out_dir, "cannot write: " + ec.message());
  return tmp;
}

void CommitOutput(const fs::path& tmp, const fs::path& out_dir) {
  std::error_code ec;
  const fs::path abs = fs::absolute(out_dir, ec);
  if (fs::exists(abs, ec)) fs::remove_all(abs, ec);
  fs::rename(tmp, abs, ec);
  if (ec) throw FileError(out_dir, "cannot write: " + ec.message());
}

struct FrameFiles {
  std::string image, mask;
  std::uintmax_t image_size = 0;
  std::vector<MaskPolygon> polygons;
};

FrameFiles WriteFrame(const fs::path& dir, int index, const RenderedFrame& frame,
                      const CameraEffects& effects) {
  FrameFiles files;
  files.image = fmt::format("images/{:04d}.png", index);
  files.mask = fmt::format("masks/{:04d}.png", index);
  const std::vector<std::uint8_t> rgb = ApplyCameraEffects(frame, effects);
  const std::vector<std::uint8_t> png = EncodePng(rgb.data(), frame.width, frame.height, 3);
  WriteBytes(dir / files.image, png);
  files.image_size = png.size();
  WriteBytes(dir / files.mask, EncodePng(frame.mask.data(), frame.width, frame.height, 1));
  files.polygons = MaskPolygons(frame.mask, frame.width, frame.height);
  return files;
}

void WriteAnnotations(const fs::path& dir, const std::vector<FrameFiles>& frames, int w, int h) {
  std::vector<AnnotatedImage> images;
  for (const FrameFiles& f : frames) images.push_back({f.image, f.image_size, w, h, f.polygons});
  WriteTextFileAtomically(dir / "annotations.via.json", ViaAnnotations(images).dump() + "\n");
  WriteTextFileAtomically(dir / "annotations.coco.json", CocoAnnotations(images).dump() + "\n");
}

SynthSummary RunSweep(const SynthOptions& o, const fs::path& dir) {
  SynthSummary summary;
  auto start = std::chrono::steady_clock::now();
  const SweepSetup setup = MakeSweep(o);
  const Scene& scene = setup.scene;
  const GroundTruthMesh gt = BuildGroundTruthMesh(scene);
  summary.build_seconds = Seconds(start);
  spdlog::info("synth: scene {} x {} vertices at {} mm, {} spalls, {:.1f} mm2 damage ({:.2f} s)",
               scene.nx, scene.ny, scene.cell_mm, gt.truth.spalls.size(), gt.truth.damage_area_mm2,
               summary.build_seconds);
  WritePly(dir / "gt_mesh.ply", gt.mesh);

  std::vector<FrameFiles> frames;
  for (size_t k = 0; k < setup.poses.size(); ++k) {
    start = std::chrono::steady_clock::now();
    const RenderedFrame frame = Render(scene, setup.intrinsics, setup.poses[k]);
    summary.render_seconds += Seconds(start);
    frames.push_back(WriteFrame(dir, static_cast<int>(k), frame, setup.effects[k]));
    if ((k + 1) % 10 == 0) spdlog::info("synth: {} / {} frames", k + 1, setup.poses.size());
  }
  WriteAnnotations(dir, frames, o.width, o.height);
  if (o.video) EncodeVideo(dir / "images", 30, dir / "video.mp4");

  json doc;
  doc["format"] = "jointdq-synth";
  doc["version"] = 1;
  doc["units"] = "mm";
  doc["seed"] = o.seed;
  doc["surface"] = std::string(SurfaceName(scene.spec.surface));
  doc["intrinsics"] = IntrinsicsToJson(setup.intrinsics);
  json jframes = json::array();
  for (size_t k = 0; k < frames.size(); ++k) {
    jframes.push_back({{"image", frames[k].image},
                       {"mask", frames[k].mask},
                       {"cam_from_world", PoseToJson(setup.poses[k])}});
  }
  doc["frames"] = jframes;
  doc["ground_truth"] = GroundTruthJson(gt.truth, "gt_mesh.ply");
  doc["markers"] = MarkersJson(scene.spec);
  if (o.video) doc["video"] = "video.mp4";
  doc["annotations"] = {{"via", "annotations.via.json"}, {"coco", "annotations.coco.json"}};
  doc["scene"] = SceneDetailsJson(scene.spec);
  WriteTextFileAtomically(dir / "scene.json", doc.dump(2) + "\n");

  summary.frames_written = static_cast<int>(frames.size());
  summary.damage_area_mm2 = gt.truth.damage_area_mm2;
  summary.jdi_percent = gt.truth.jdi_percent;
  summary.spalls = static_cast<int>(gt.truth.spalls.size());
  return summary;
}

}  // namespace

std::vector<DatasetSample> DrawDataset(const SynthOptions& o) {
  std::vector<DatasetSample> samples;
  Rng master(o.seed);
  const std::optional<Surface> fixed = FixedSurface(o.surface);
  for (int n = 0; n < o.dataset; ++n) {
    DatasetSample sample;
    sample.sample_seed = master.Seed64();
    Rng rng(sample.sample_seed);
    // Camera: any height, tilt and joint orientation, looking somewhere along the joint.
    CameraIntrinsics k = PhoneIntrinsics(o.width, o.height);
    k.fx = k.fy = k.fx * rng.Uniform(0.85, 1.2);
    k.cx += rng.Uniform(-0.01, 0.01) * o.width;
    k.cy += rng.Uniform(-0.01, 0.01) * o.height;
    k.k1 = rng.Uniform(-0.15, 0.08);
    k.k2 = rng.Uniform(-0.04, 0.06);
    const double height = rng.Uniform(o.min_height_mm, o.max_height_mm);
    const Eigen::Vector3d target(rng.Uniform(-30, 530), rng.Normal(0, 0.08 * height), 0);
    const Pose pose =
        LookAtPose(target, height, rng.Uniform(0, std::max(o.max_tilt_deg, 35.0)) * kDeg,
                   rng.Uniform(0, 2 * std::numbers::pi), rng.Uniform(0, 2 * std::numbers::pi),
                   rng.Uniform(-0.2, 0.2));
    SceneRandomOptions so;
    so.surface = fixed;
    so.domain = GroundFootprint({pose}, k, 20, DomainLimit());
    so.cell_mm = o.cell_mm > 0 ? o.cell_mm : AutoCell({pose}, k);
    so.num_markers = o.markers ? rng.UniformInt(1, 3) : 0;
    so.allow_no_damage = true;
    so.damage_bias = 0.5;  // training frames need damage to learn from
    so.extra_stains = o.extra_stains;
    sample.scene = RandomSceneSpec(rng.Seed64(), so);
    CameraEffects e = RandomEffects(rng, o);
    e.exposure_bias = std::exp(rng.Normal(0, 0.25));
    if (o.motion_blur && rng.Chance(0.5)) {
      e.motion_blur_px = rng.Uniform(1, 8);
      e.motion_angle_rad = rng.Uniform(0, std::numbers::pi);
    }
    sample.intrinsics = k;
    sample.cam_from_world = pose;
    sample.effects = e;
    samples.push_back(std::move(sample));
  }
  return samples;
}

namespace {

SynthSummary RunDataset(const SynthOptions& o, const fs::path& dir) {
  SynthSummary summary;
  const std::vector<DatasetSample> samples = DrawDataset(o);
  const size_t count = samples.size();
  std::vector<FrameFiles> frames(count);
  std::vector<json> jframes(count);
  std::vector<double> build_seconds(count, 0.0), render_seconds(count, 0.0);
  // Every sample carries its own seeds, so the samples render side by side, one per thread,
  // into their own slots: the files are byte for byte those of a one-thread run. Building and
  // encoding a frame is mostly serial, so this is where a dataset's threads pay; the loops
  // inside one frame then run on the thread that renders it.
  std::exception_ptr failure;
  std::atomic<bool> failed = false;
  std::atomic<int> done = 0;
#pragma omp parallel for schedule(dynamic, 1) if (count > 1)
  for (size_t n = 0; n < count; ++n) {
    if (failed) continue;
    try {
      const DatasetSample& sample = samples[n];
      const CameraIntrinsics& k = sample.intrinsics;
      const Pose& pose = sample.cam_from_world;
      auto start = std::chrono::steady_clock::now();
      const Scene scene = BuildScene(sample.scene);
      const GroundTruthMesh gt = BuildGroundTruthMesh(scene);
      build_seconds[n] = Seconds(start);
      start = std::chrono::steady_clock::now();
      const RenderedFrame frame = Render(scene, k, pose);
      render_seconds[n] = Seconds(start);
      frames[n] = WriteFrame(dir, static_cast<int>(n), frame, sample.effects);
      jframes[n] = {{"image", frames[n].image},
                    {"mask", frames[n].mask},
                    {"cam_from_world", PoseToJson(pose)},
                    {"intrinsics", IntrinsicsToJson(k)},
                    {"sample_seed", sample.sample_seed},
                    {"surface", std::string(SurfaceName(scene.spec.surface))},
                    {"ground_truth", GroundTruthJson(gt.truth, "")},
                    {"markers", MarkersJson(scene.spec)},
                    {"scene", SceneDetailsJson(scene.spec)}};
      if (const int written = ++done; written % 10 == 0)
        spdlog::info("synth: {} / {} samples", written, o.dataset);
    } catch (...) {
#pragma omp critical(jointdq_synth_dataset_failure)
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  }
  if (failure) std::rethrow_exception(failure);
  for (size_t n = 0; n < count; ++n) {
    summary.build_seconds += build_seconds[n];
    summary.render_seconds += render_seconds[n];
  }
  WriteAnnotations(dir, frames, o.width, o.height);
  json doc;
  doc["format"] = "jointdq-synth";
  doc["version"] = 1;
  doc["mode"] = "dataset";
  doc["units"] = "mm";
  doc["seed"] = o.seed;
  doc["surface"] = std::string(SurfaceChoiceName(o.surface));
  doc["intrinsics"] = IntrinsicsToJson(PhoneIntrinsics(o.width, o.height));
  doc["frames"] = jframes;
  doc["annotations"] = {{"via", "annotations.via.json"}, {"coco", "annotations.coco.json"}};
  WriteTextFileAtomically(dir / "scene.json", doc.dump(2) + "\n");
  summary.frames_written = o.dataset;
  return summary;
}

constexpr SurfaceChoice kSurfaceChoices[] = {SurfaceChoice::kSidewalk, SurfaceChoice::kParking,
                                             SurfaceChoice::kJpcp, SurfaceChoice::kRandom};

}  // namespace

std::optional<Surface> FixedSurface(SurfaceChoice choice) {
  switch (choice) {
    case SurfaceChoice::kSidewalk:
      return Surface::kSidewalk;
    case SurfaceChoice::kParking:
      return Surface::kParking;
    case SurfaceChoice::kJpcp:
      return Surface::kJpcp;
    case SurfaceChoice::kRandom:
      break;
  }
  return std::nullopt;
}

std::string_view SurfaceChoiceName(SurfaceChoice choice) {
  const std::optional<Surface> fixed = FixedSurface(choice);
  return fixed ? SurfaceName(*fixed) : "random";
}

SurfaceChoice ParseSurfaceChoice(std::string_view name) {
  for (SurfaceChoice c : kSurfaceChoices) {
    if (SurfaceChoiceName(c) == name) return c;
  }
  throw InputError("--surface: unknown surface '" + std::string(name) +
                   "' (choose sidewalk, parking, jpcp or random)");
}

std::map<std::string, SurfaceChoice> SurfaceChoicesByName() {
  std::map<std::string, SurfaceChoice> by_name;
  for (SurfaceChoice c : kSurfaceChoices) by_name[std::string(SurfaceChoiceName(c))] = c;
  return by_name;
}

void SynthOptions::Check() const {
  if (out_dir.empty()) throw InputError("--out: give the output folder");
  if (frames <= 0)
    throw InputError("--frames must be positive (got " + std::to_string(frames) + ")");
  if (frames > 100000) throw InputError("--frames: at most 100000");
  if (width <= 0 || height <= 0) {
    throw InputError("--width and --height must be positive (got " + std::to_string(width) + "x" +
                     std::to_string(height) + ")");
  }
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    throw InputError("--width and --height must be between 16 and 8192 pixels");
  }
  if (dataset < 0)
    throw InputError("--dataset must not be negative (got " + std::to_string(dataset) + ")");
  if (jpeg_quality < -1 || jpeg_quality > 100) throw InputError("--jpeg-quality must be 0..100");
  CheckPositive(min_height_mm, "--min-height-mm");
  CheckPositive(max_height_mm, "--max-height-mm");
  if (min_height_mm > max_height_mm) throw InputError("--min-height-mm exceeds --max-height-mm");
  if (min_height_mm < 100) throw InputError("--min-height-mm: at least 100 mm");
  if (!std::isfinite(weave_mm) || weave_mm < 0 || weave_mm > 300) {
    throw InputError("--weave-mm must be between 0 and 300");
  }
  if (!std::isfinite(side_mm) || std::abs(side_mm) > 400) {
    throw InputError("--side-mm must be between -400 and 400");
  }
  if (!std::isfinite(max_tilt_deg) || max_tilt_deg < 0 || max_tilt_deg > 50) {
    throw InputError("--max-tilt-deg must be between 0 and 50");
  }
  if (cell_mm != 0) {
    CheckPositive(cell_mm, "--cell-mm");
    if (cell_mm < 0.2 || cell_mm > 5) throw InputError("--cell-mm must be between 0.2 and 5");
  }
  if (extra_stains < 0 || extra_stains > 20) throw InputError("--extra-stains must be 0..20");
  if (threads < 0) throw InputError("--threads must not be negative");
}

SweepSetup MakeSweep(const SynthOptions& o) {
  o.Check();
  Rng rng(o.seed);
  SweepSetup setup;
  setup.intrinsics = PhoneIntrinsics(o.width, o.height);
  if (o.distortion) {
    setup.intrinsics.k1 = rng.Uniform(-0.12, 0.06);
    setup.intrinsics.k2 = rng.Uniform(-0.03, 0.05);
  }
  TrajectoryOptions t;
  t.num_frames = o.frames;
  t.min_height_mm = o.min_height_mm;
  t.max_height_mm = o.max_height_mm;
  t.max_tilt_deg = o.max_tilt_deg;
  t.weave_mm = o.weave_mm;
  t.side_mm = o.side_mm;
  setup.poses = HandheldTrajectory(rng.Seed64(), t);
  SceneRandomOptions so;
  so.surface = FixedSurface(o.surface);
  so.domain = GroundFootprint(setup.poses, setup.intrinsics, 20, DomainLimit());
  so.cell_mm = o.cell_mm > 0 ? o.cell_mm : AutoCell(setup.poses, setup.intrinsics);
  so.num_markers = o.markers ? 4 : 0;
  so.extra_stains = o.extra_stains;
  setup.scene = BuildScene(RandomSceneSpec(rng.Seed64(), so));
  // Camera effects: fixed per sweep, exposure drifting and jumping a little between frames.
  const CameraEffects base = RandomEffects(rng, o);
  const double shutter = rng.Uniform(0.015, 0.08);  // exposure time / frame interval
  double exposure_log = 0;
  for (size_t k = 0; k < setup.poses.size(); ++k) {
    CameraEffects e = base;
    exposure_log = 0.85 * exposure_log + rng.Normal(0, 0.06);
    e.exposure_bias = std::exp(exposure_log);
    e.noise_seed = base.noise_seed + k;
    if (o.motion_blur && setup.poses.size() > 1) {
      const size_t a = k > 0 ? k - 1 : k, b = k > 0 ? k : k + 1;
      SetMotionBlur(rng, setup.intrinsics, setup.poses[a], setup.poses[b], shutter, e);
    }
    setup.effects.push_back(e);
  }
  return setup;
}

SynthSummary RunSynth(const SynthOptions& o) {
  o.Check();
  if (o.threads > 0) omp_set_num_threads(o.threads);
  const fs::path tmp = PrepareOutput(o.out_dir);
  try {
    SynthSummary summary = o.dataset > 0 ? RunDataset(o, tmp) : RunSweep(o, tmp);
    CommitOutput(tmp, o.out_dir);
    return summary;
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace jointdq::synth
