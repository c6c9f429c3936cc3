#include "reconstruct/reconstruct.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "core/allocator.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "io/ply_writer.h"
#include "reconstruct/colmap_sfm.h"
#include "reconstruct/exif.h"
#include "reconstruct/joint_line.h"
#include "reconstruct/markers.h"

namespace jointdq::reconstruct {

void ReconstructOptions::Check() const {
  if (input.empty()) throw InputError("no input video or image folder given");
  if (out_dir.empty()) throw InputError("--out: no output folder given");
  if (marker_mm < 0 || !std::isfinite(marker_mm)) {
    throw InputError("--marker-mm must be a positive size in mm");
  }
  if (assume_length_mm < 0 || !std::isfinite(assume_length_mm)) {
    throw InputError("--assume-length-mm must be a positive length in mm");
  }
  if (min_frames < 2) throw InputError("the minimum frame count must be at least 2");
  features.Check();
  matching.Check();
  video.Check();
  if (threads < 1) throw InputError("--threads must be at least 1");
  if (intrinsics && !(intrinsics->fx > 0 && intrinsics->fy > 0)) {
    throw InputError("--intrinsics: focal lengths must be positive");
  }
  if (!(band_mm >= 0) || !(max_depth_mm >= 0)) {
    throw InputError("--band-mm and --max-depth-mm must be >= 0");
  }
  if (!(max_camera_height_mm >= 0)) throw InputError("the camera height limit must be >= 0 mm");
  if (!(max_across_deg >= 0 && max_across_deg < 90)) {
    throw InputError("the one-sided sweep limit must be in [0, 90) degrees");
  }
  if (!dense && (!colors_dir.empty() || !probability_dir.empty())) {
    throw InputError("--colors and --probability need the dense surface (drop --no-dense)");
  }
  DenseOptions d = dense_options;
  d.threads = threads;
  d.Check();
}

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void Warn(ReconstructResult& r, const std::string& w) {
  spdlog::warn("reconstruct: {}", w);
  r.warnings.push_back(w);
}

// A folder this run creates is removed again when the run fails: bad input leaves nothing.
struct RemoveOnFailure {
  fs::path dir;
  int exceptions = std::uncaught_exceptions();
  ~RemoveOnFailure() {
    std::error_code ignored;
    if (!dir.empty() && std::uncaught_exceptions() > exceptions) fs::remove_all(dir, ignored);
  }
};

// The input frames and, matched to them by stem, the colour-masked frames and probability maps.
struct FrameSet {
  std::vector<fs::path> frames, colors, probability;
  std::vector<FrameOrientation> orientation;  // parallel to frames
  std::vector<int> camera_of_frame;           // parallel to frames
  std::vector<std::string> camera_labels;     // per camera
  PixelTurn sensor_turn;                      // from the first camera's stored pixels to the frames
};

// The colour-masked frames and probability maps of the frames, when given.
void MatchColors(const ReconstructOptions& options, FrameSet& set) {
  if (!options.colors_dir.empty()) {
    set.colors = MatchByStem(set.frames, options.colors_dir, "colour-masked");
  }
  if (!options.probability_dir.empty()) {
    set.probability = MatchByStem(set.frames, options.probability_dir, "probability");
  }
}

FrameSet ListFrames(const ReconstructOptions& options) {
  FrameSet set;
  OrientedFrames oriented;
  if (options.oriented_frames) {
    oriented = *options.oriented_frames;
  } else if (fs::is_directory(options.input)) {
    oriented = OrientFrames(ListImages(options.input), options.out_dir / "frames", options.threads);
  } else {
    oriented = VideoOrientedFrames(
        options.input,
        ExtractVideoKeyframes(options.input, options.out_dir / "frames", options.video));
  }
  set.frames = std::move(oriented.frames);
  set.orientation = std::move(oriented.orientation);
  set.sensor_turn = oriented.sensor_turn;
  const int n = static_cast<int>(set.frames.size());
  for (int f = 0; f < n; ++f) set.camera_of_frame.push_back(oriented.CameraOf(f));
  set.camera_labels = oriented.camera_labels;
  if (set.camera_labels.empty()) set.camera_labels.emplace_back();
  if (n < options.min_frames) {
    throw FileError(options.input, fmt::format("{} frame{}, at least {} needed", n,
                                               n == 1 ? "" : "s", options.min_frames));
  }
  // Checked before the long steps, unless they are still being written.
  if (!options.await_colors) MatchColors(options, set);
  return set;
}

// What the steps after the frames work from: the matching and feature options for this input,
// and which engine and scale it uses.
struct Plan {
  MatchOptions matching;
  FeatureOptions features;
  bool use_colmap = false;
  bool want_markers = false;
};

Plan MakePlan(const ReconstructOptions& options, int frames) {
  Plan plan;
  plan.matching = options.matching;
  if (!plan.matching.exhaustive && frames <= options.exhaustive_up_to &&
      fs::is_directory(options.input)) {
    plan.matching.exhaustive = true;  // a small photo set: unordered, match every pair
  }
  plan.features = options.features;
  if (plan.matching.exhaustive && options.exhaustive_features > 0) {
    plan.features.max_features = options.exhaustive_features;
  }
  plan.use_colmap = options.sfm_backend == SfmBackend::kColmap;
  plan.want_markers = options.marker_mm > 0 || !options.marker_mm_by_id.empty();
  return plan;
}

// Per-frame detections: features (for the built-in SfM) and scale markers.
struct Detections {
  std::vector<FrameFeatures> features;
  std::vector<std::vector<MarkerDetection>> markers;
  std::vector<cv::Size> camera_size;  // of every frame of each camera
};

Detections DetectInFrames(const ReconstructOptions& options, const Plan& plan,
                          const FrameSet& set) {
  const std::vector<fs::path>& frames = set.frames;
  const int n = static_cast<int>(frames.size());
  Detections d;
  d.features.resize(n);
  d.markers.resize(n);
  std::vector<cv::Size> sizes(n);
  std::optional<Progress> progress;
  if (!options.quiet) progress.emplace("features", n);
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  ParallelFor(n, options.threads, [&](int f) {
    const cv::Mat bgr = cv::imread(frames[f].string(), cv::IMREAD_COLOR);
    if (bgr.empty()) throw FileError(frames[f], "cannot read the image");
    sizes[f] = bgr.size();
    if (!plan.use_colmap) d.features[f] = ExtractFeatures(bgr, plan.features);
    if (plan.want_markers) d.markers[f] = DetectMarkers(bgr, f);
    const int count = ++done;
    if (progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      progress->Update(count);
    }
  });
  if (progress) progress->Finish();
  // Every frame of a camera has its size (oriented frames do; a video's decoder or a caller's
  // list might not).
  d.camera_size.assign(set.camera_labels.size(), cv::Size());
  for (int f = 0; f < n; ++f) {
    cv::Size& size = d.camera_size[static_cast<size_t>(set.camera_of_frame[f])];
    if (size.empty()) size = sizes[f];
    if (sizes[f] != size) {
      throw FileError(frames[f],
                      fmt::format("is {}x{}, the other frames of its camera {}x{}: all frames of "
                                  "one camera must have one size",
                                  sizes[f].width, sizes[f].height, size.width, size.height));
    }
  }
  int textured = 0;
  for (int f = 0; f < n; ++f) {
    if (static_cast<int>(d.features[f].keypoints.size()) >= options.matching.min_inliers) {
      ++textured;
    }
  }
  if (textured < 2 && !plan.use_colmap) {
    throw FileError(options.input,
                    fmt::format("only {} of {} frames show enough texture to match (at least {} "
                                "features each): blank, blurred or over-exposed frames?",
                                textured, n, options.matching.min_inliers));
  }
  return d;
}

// One camera's intrinsics at full resolution: given (rescaled to the frames' size), from the
// EXIF of its first frame `first`, or guessed. `name` is "" for the only camera, else how
// messages name it.
CameraIntrinsics StartingIntrinsics(const ReconstructOptions& options, const fs::path& first,
                                    cv::Size size, const PixelTurn& sensor_turn,
                                    const std::string& name, std::string& source,
                                    ReconstructResult& result) {
  source = options.intrinsics ? "given" : "guessed";
  std::optional<ExifFocal> exif;
  if (!options.intrinsics) exif = FocalFromExif(first, size.width, size.height);
  CameraIntrinsics k = options.intrinsics.value_or(exif ? exif->intrinsics
                                                        : GuessIntrinsics(size.width, size.height));
  if (exif) source = "exif: " + exif->source;
  const bool transposed = k.width > 0 && k.height > 0 && k.width != k.height &&
                          (k.width > k.height) != (size.width > size.height);
  if (transposed) {
    // Given for the camera's pictures the other way up: those it stores, turned as the frames.
    if (!sensor_turn.SwapsSides()) {
      throw InputError(fmt::format(
          "--intrinsics: they are for {}x{} pictures, the frames are {}x{} and were not turned: "
          "give the intrinsics of the frames as they are",
          k.width, k.height, size.width, size.height));
    }
    k = TurnedIntrinsics(k, sensor_turn);
  }
  if (k.width == 0 || k.height == 0) {
    k.width = size.width;
    k.height = size.height;
  } else if (k.width != size.width || k.height != size.height) {
    // Intrinsics for another picture size of the same camera: rescale.
    const double f = static_cast<double>(size.width) / k.width;
    k = k.Scaled(f);
    k.width = size.width;
    k.height = size.height;
  }
  const std::string of = name.empty() ? "" : " (" + name + ")";
  if (exif) {
    spdlog::info(
        "reconstruct: focal length {:.0f} px from {} of {}{}, refined in bundle adjustment", k.fx,
        exif->source, first.filename().string(), of);
  } else if (!options.intrinsics) {
    Warn(result, fmt::format("no intrinsics given and no EXIF focal length{}: focal length "
                             "guessed as {:.0f} px and refined in bundle adjustment",
                             of, k.fx));
  }
  return k;
}

// Given intrinsics describe one camera: refused for frames of several, before any feature is
// computed.
void CheckGivenIntrinsics(const ReconstructOptions& options, const FrameSet& set) {
  const int cameras = static_cast<int>(set.camera_labels.size());
  if (!options.intrinsics || cameras <= 1) return;
  std::string names;
  for (int c = 0; c < cameras; ++c) {
    names += fmt::format("{}{}", c ? "; " : "", set.camera_labels[static_cast<size_t>(c)]);
  }
  throw InputError(fmt::format(
      "--intrinsics: they describe one camera, and the frames come from {} ({}): leave "
      "--intrinsics out (each camera's EXIF focal length is used), or give the frames of one "
      "camera",
      cameras, names));
}

// Every camera's starting intrinsics; result.intrinsics_source says where they came from.
FrameCameras StartingCameras(const ReconstructOptions& options, const FrameSet& set,
                             const Detections& detections, ReconstructResult& result) {
  const int cameras = static_cast<int>(set.camera_labels.size());
  FrameCameras fc;
  fc.camera_of_frame = set.camera_of_frame;
  result.intrinsics_source.clear();
  for (int c = 0; c < cameras; ++c) {
    const auto first_frame =
        static_cast<size_t>(std::find(set.camera_of_frame.begin(), set.camera_of_frame.end(), c) -
                            set.camera_of_frame.begin());
    // EXIF is read from the input picture (a turned copy has none).
    const fs::path& first =
        first_frame < set.orientation.size() && set.orientation[first_frame].rewritten
            ? set.orientation[first_frame].source
            : set.frames[first_frame];
    const std::string name =
        cameras > 1 ? fmt::format("camera {}: {}", c + 1, set.camera_labels[static_cast<size_t>(c)])
                    : "";
    std::string source;
    fc.cameras.push_back(StartingIntrinsics(options, first,
                                            detections.camera_size[static_cast<size_t>(c)],
                                            set.sensor_turn, name, source, result));
    result.intrinsics_source +=
        cameras > 1 ? fmt::format("{}camera {}: {}", c ? "; " : "", c + 1, source) : source;
  }
  return fc;
}

// The SfM model and the markers' scale of it.
struct ScaledModel {
  Reconstruction rec;
  double mm_per_unit = 0;                   // 0: no marker scale
  std::vector<TriangulatedMarker> markers;  // model units until the model is aligned
  SfmStats stats;
  double scale_seconds = 0;
};

// Focal lengths bundle adjustment starts from (of the first camera; the others' are scaled
// alike): the EXIF or guessed one, then, when the scale markers disagree on the resulting model
// (on a nearly planar slab a start far from the true focal length can settle in a bent model:
// joint 7203 from 1.2 x 1920 px), others spread around it. The first model whose markers agree
// is kept.
std::vector<double> FocalStarts(const ReconstructOptions& options, const Plan& plan,
                                const CameraIntrinsics& k) {
  std::vector<double> starts = {k.fx};
  if (!options.intrinsics && !plan.use_colmap && plan.want_markers) {
    const double side = std::max(k.width, k.height);
    for (double m : {kGuessedFocalPerSide, 1.2, 1.0, 0.7, 1.5}) {
      if (std::abs(m * side - k.fx) > 0.05 * k.fx) starts.push_back(m * side);
    }
  }
  return starts;
}

Reconstruction RunSfmOnce(const ReconstructOptions& options, const Plan& plan,
                          const std::vector<fs::path>& frames, const Detections& detections,
                          const std::vector<PairMatches>& pairs, const FrameCameras& k,
                          const FrameCameras& k_start, SfmOptions& so, SfmStats& stats,
                          ReconstructResult& result) {
  const int n = static_cast<int>(frames.size());
  std::optional<Progress> progress;
  if (!options.quiet) {
    progress.emplace("structure from motion", n);
    so.on_registered = [&](int registered) { progress->Update(registered); };
  }
  Reconstruction rec;
  if (plan.use_colmap) {
    ColmapOptions co;
    co.exhaustive = plan.matching.exhaustive;
    co.overlap = plan.matching.window;
    co.max_image_size = options.features.max_image_size;
    co.threads = options.threads;
    std::optional<CameraIntrinsics> given;
    if (options.intrinsics) given = k.cameras[0];  // COLMAP has one start: the given intrinsics
    rec = RunColmapSfm(frames, given, options.out_dir / "colmap", co, &result.seconds, &k);
  } else {
    rec = IncrementalSfm(detections.features, pairs, k_start, so, &stats);
  }
  if (progress) {
    so.on_registered = nullptr;  // the display ends with this attempt
    progress->Finish(fmt::format("{} of {} frames registered", rec.NumRegistered(), n));
  }
  return rec;
}

ScaledModel SolveScaledModel(const ReconstructOptions& options, const Plan& plan,
                             const std::vector<fs::path>& frames, const Detections& detections,
                             const std::vector<PairMatches>& pairs, const FrameCameras& k,
                             ReconstructResult& result) {
  SfmOptions so = options.sfm;
  so.threads = options.threads;
  if (options.intrinsics && !options.refine_given_intrinsics) {
    // Calibrated intrinsics stay fixed: on a nearly planar slab seen from above, focal length
    // and distance trade off and few frames cannot separate them.
    so.refine_focal = false;
    so.refine_distortion = false;
  }
  const std::vector<double> focal_starts = FocalStarts(options, plan, k.cameras[0]);
  std::vector<MarkerDetection> all_markers;
  for (const auto& m : detections.markers)
    all_markers.insert(all_markers.end(), m.begin(), m.end());
  ScaledModel model;
  double first_spread = 0;
  for (size_t attempt = 0; attempt < focal_starts.size(); ++attempt) {
    FrameCameras k_start = k;
    const double factor = focal_starts[attempt] / k.cameras[0].fx;
    for (size_t c = 0; c < k.cameras.size(); ++c) {
      const CameraIntrinsics& kc = k.cameras[c];
      const double focal = c == 0 ? focal_starts[attempt] : kc.fx * factor;
      k_start.cameras[c].fx = focal;
      k_start.cameras[c].fy = kc.fy * focal / kc.fx;
    }
    SfmStats attempt_stats;
    model.rec =
        RunSfmOnce(options, plan, frames, detections, pairs, k, k_start, so, attempt_stats, result);
    model.stats.bundle_seconds += attempt_stats.bundle_seconds;
    model.stats.bundle_runs += attempt_stats.bundle_runs;
    model.stats.init_i = attempt_stats.init_i;
    model.stats.init_j = attempt_stats.init_j;
    // Metric scale. Only the markers' disagreement makes another start worth it; any other
    // problem with them (none seen twice) is reported at once.
    if (!plan.want_markers) break;
    const auto t_scale = Clock::now();
    model.markers = TriangulateMarkers(model.rec, all_markers);
    const bool last = attempt + 1 == focal_starts.size();
    const MarkerScale ms = ScaleFromMarkers(
        model.markers, options.marker_mm, options.marker_mm_by_id,
        last ? options.marker_max_spread : std::numeric_limits<double>::infinity());
    model.scale_seconds += Since(t_scale);
    if (ms.max_relative_spread > options.marker_max_spread) {
      if (attempt == 0) first_spread = ms.max_relative_spread;
      continue;
    }
    model.mm_per_unit = ms.mm_per_unit;
    result.scale_source = "markers";
    result.scale_relative_uncertainty = ms.relative_uncertainty;
    if (attempt > 0) {
      Warn(result, fmt::format("the markers disagreed by up to {:.1f}% on the model bundle "
                               "adjustment found from a focal length of {:.0f} px; restarted "
                               "from {:.0f} px",
                               100 * first_spread, focal_starts[0], focal_starts[attempt]));
    }
    break;
  }
  return model;
}

void WarnUnregistered(const Reconstruction& rec, const std::vector<fs::path>& frames,
                      ReconstructResult& result) {
  const int n = static_cast<int>(frames.size());
  if (result.frames_registered >= n) return;
  std::string names;
  for (int f = 0; f < n && names.size() < 200; ++f) {
    if (!rec.cam_from_world[f])
      names += (names.empty() ? "" : ", ") + frames[f].filename().string();
  }
  Warn(result, fmt::format("{} of {} frames registered; not registered: {}",
                           result.frames_registered, n, names));
}

// Applies `s` to the model and to the markers' corners.
void TransformModel(ScaledModel& model, const Similarity3& s) {
  model.rec.Transform(s);
  for (TriangulatedMarker& m : model.markers) {
    for (auto& c : m.corners) c = s.Apply(c);
  }
}

// Slab alignment, then the assumed-length scale when no markers gave one. Threshold: 1 mm when
// metric, else 0.2% of the median camera distance.
SlabAlignment AlignModel(const ReconstructOptions& options, ScaledModel& model,
                         ReconstructResult& result) {
  Reconstruction& rec = model.rec;
  AlignmentOptions ao;
  if (model.mm_per_unit == 0) {
    std::vector<double> dist;
    for (const Track& t : rec.tracks) {
      if (!t.triangulated) continue;
      for (const Observation& o : t.observations) {
        if (rec.cam_from_world[o.frame]) {
          dist.push_back((*rec.cam_from_world[o.frame] * t.xyz).z());
          break;
        }
      }
    }
    std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
    const double median = dist.empty() ? 1.0 : dist[dist.size() / 2];
    ao.plane_threshold = 0.002 * median;
    ao.below_slab = 0.005 * median;
  }
  const SlabAlignment align = AlignToSlab(rec, ao);
  rec.Transform(align.world_from_model);
  for (TriangulatedMarker& m : model.markers) {
    for (auto& c : m.corners) {
      c = align.world_from_model.Apply(model.mm_per_unit > 0 ? model.mm_per_unit * c : c);
    }
  }
  if (model.mm_per_unit == 0 && options.assume_length_mm > 0) {
    double band = 1e30;
    const double length = ObservedJointLength(rec, ao.plane_threshold, band);
    if (length <= 0) throw InputError("--assume-length-mm: cannot measure the observed joint");
    model.mm_per_unit = options.assume_length_mm / length;
    rec.Transform(
        Similarity3{model.mm_per_unit, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
    result.scale_source = "assumed-length";
    result.scale_relative_uncertainty = 0.05;  // the observed length is a rough measure
  }
  if (model.mm_per_unit == 0 && options.require_metric) {
    throw NoMetricScale(
        "no metric scale (no AprilTag markers of a known size were seen and no "
        "--assume-length-mm was given), so no JDI in mm2 can be measured; print markers beside "
        "the joint and give --marker-mm, or give --assume-length-mm");
  }
  if (model.mm_per_unit == 0) {
    result.scale_source = "none";
    Warn(result,
         "no metric scale: give --marker-mm (AprilTag tag36h11 markers in view) or "
         "--assume-length-mm; outputs are in arbitrary units, not mm");
  }
  result.mm_per_unit = model.mm_per_unit;
  result.plane_inliers = align.plane_inliers;
  result.plane_rms =
      align.plane_rms *
      (model.mm_per_unit > 0 && result.scale_source == "assumed-length" ? model.mm_per_unit : 1.0);
  result.joint_direction = align.joint_method;
  return align;
}

void MeasureCameraHeights(const ReconstructOptions& options, const Reconstruction& rec,
                          ReconstructResult& result) {
  std::vector<double> heights;
  for (const auto& pose : rec.cam_from_world) {
    if (pose) heights.push_back(CameraCenter(*pose).z());
  }
  if (!heights.empty()) {
    std::sort(heights.begin(), heights.end());
    result.camera_height_median = heights[heights.size() / 2];
    result.camera_height_min = heights.front();
    result.camera_height_max = heights.back();
  }
  if (result.Metric() && options.max_camera_height_mm > 0 &&
      result.camera_height_median > options.max_camera_height_mm) {
    Warn(result,
         fmt::format(
             "the camera was a median {:.0f} mm above the slab: from above {:.0f} mm "
             "each spall is fewer pixels and the damage beside the sawcut groove is "
             "under-measured (docs/validation.md, \"The camera's height\"); film from 300-500 mm",
             result.camera_height_median, options.max_camera_height_mm));
  }
}

// Warns when every view looked across the sawcut groove (y = 0) from the same side.
void WarnOneSidedSweep(const ReconstructOptions& options, const Reconstruction& rec,
                       ReconstructResult& result) {
  if (options.max_across_deg <= 0) return;
  std::vector<Eigen::Vector3d> centres;
  for (const auto& pose : rec.cam_from_world) {
    if (pose) centres.push_back(CameraCenter(*pose));
  }
  const SweepSide side = MeasureSweepSide(centres);
  if (!side.OneSided(options.max_across_deg)) return;
  Warn(result,
       fmt::format("the camera looked at the sawcut groove from one side ({:.0f} % of the frames, "
                   "a median {:.0f} degrees from the vertical): no view sees into the groove, "
                   "whose middle is then built as a ridge and whose walls may count as damage, "
                   "so the JDI may read high (docs/validation.md, \"The 3D stage alone on twelve "
                   "joints\"). Film again with the camera over the sawcut, pointing down",
                   100 * side.one_side_share, side.median_across_deg));
}

// The turn about z that puts x along the groove `line` and y = 0 on it.
Similarity3 GrooveTurn(const JointLine& line) {
  const double angle = std::atan(line.slope);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d on_line = R * Eigen::Vector3d(0, line.offset, 0);
  return {1.0, R, Eigen::Vector3d(0, -on_line.y(), 0)};
}

// Turns the world about z so that x runs along the sawcut groove found in the dense surface and
// y = 0 is on it.
void AlignToGroove(const JointLine& line, ScaledModel& model, DenseResult& dense,
                   ReconstructResult& result) {
  const double angle = std::atan(line.slope);
  const Similarity3 turn = GrooveTurn(line);
  TransformModel(model, turn);
  for (auto& p : dense.mesh.positions) p = turn.Apply(p);
  result.joint_direction = fmt::format(
      "sawcut groove in the dense surface ({} of {} grid columns, turned by {:.2f} deg)",
      line.support, line.candidates, angle * 180 / M_PI);
}

DenseSummary SummariseDense(const DenseResult& d, const FrameSet& set) {
  DenseSummary s;
  s.cell = d.cell;
  s.grid_width = d.grid_width;
  s.grid_height = d.grid_height;
  s.x0 = d.x0;
  s.y0 = d.y0;
  s.z_min = d.z_min;
  s.z_max = d.z_max;
  s.z_step = d.z_step;
  s.window = d.window;
  s.groove_window = d.groove_window;
  s.valid_cells = d.valid_cells;
  s.filled_cells = d.filled_cells;
  s.sweep_views = d.sweep_views;
  s.color_views = d.color_views;
  s.colors = set.colors.empty() ? "frames" : "colour-masked frames";
  s.damage = set.probability.empty() ? "none" : "probability maps";
  return s;
}

// The dense surface in the aligned world, x then turned along the sawcut groove found in it and
// the mesh cropped to the band about the joint.
DenseResult BuildDense(const ReconstructOptions& options, const FrameSet& set, ScaledModel& model,
                       ReconstructResult& result) {
  const Reconstruction& rec = model.rec;
  DenseInput di;
  di.cameras = rec.cameras;
  di.frames = set.frames;
  di.cam_from_world = rec.cam_from_world;
  for (const Track& t : rec.tracks) {
    if (t.triangulated) di.sparse_points.push_back(t.xyz);
  }
  di.colors = set.colors;
  di.probability = set.probability;
  di.orientation = set.orientation;
  DenseOptions dopt = options.dense_options;
  dopt.threads = options.threads;
  // The sweep covers a wider band: the groove line found in it turns the frame a little.
  double band = 0;
  if (model.mm_per_unit > 0) {
    band = dopt.band > 0 ? dopt.band : options.band_mm;
    if (band > 0) dopt.band = band + 40;
    if (dopt.max_depth == 0) dopt.max_depth = options.max_depth_mm;
  }
  std::optional<Progress> progress;
  if (!options.quiet) progress.emplace("dense surface", 1);
  DenseResult dense = BuildDenseGeometry(di, dopt);
  if (!dense.warning.empty()) Warn(result, dense.warning);
  if (!dense.mesh.triangles.empty()) {
    // x along the sawcut groove, y = 0 on it (groove: 5 mm below the slab when metric).
    // Sawcuts are a few mm wide (3-10 mm in synth); the groove or its sealant lies >= 3 mm low.
    const JointLine line = model.mm_per_unit > 0
                               ? DetectJointLine(dense, 3.0, 12.0)
                               : DetectJointLine(dense, 6 * dense.cell, 24 * dense.cell);
    // Colours and damage only for the vertices the band keeps (a quarter of the sweep's are
    // outside it), voted while the mesh is still in the frame of the sweep's height field.
    std::vector<char> keep;
    if (band > 0) {
      const Similarity3 turn = line.found ? GrooveTurn(line) : Similarity3{};
      keep.reserve(dense.mesh.positions.size());
      for (const Eigen::Vector3d& p : dense.mesh.positions) {
        keep.push_back(std::abs(turn.Apply(p).y()) <= band ? 1 : 0);
      }
    }
    ColorDenseSurface(di, dopt, keep, dense);
    if (line.found) {
      AlignToGroove(line, model, dense, result);
      if (model.mm_per_unit > 0) {
        result.groove_width_mm = line.width;
        WarnOneSidedSweep(options, model.rec, result);
      }
    } else {
      Warn(result,
           "no sawcut groove found in the dense surface: x follows the camera path instead, and "
           "the groove is not kept out of the damage. Film the joint again in one straight, "
           "slow pass along it, 300-500 mm above the slab, with the sawcut in every frame");
    }
    if (band > 0) CropToBand(dense.mesh, band);
  }
  if (progress) {
    progress->Finish(fmt::format("{} vertices, {} faces", dense.mesh.num_vertices(),
                                 dense.mesh.num_triangles()));
  }
  for (const auto& [step, sec] : dense.seconds) result.seconds["dense_" + step] = sec;
  result.dense = SummariseDense(dense, set);
  return dense;
}

// sparse.ply and mesh.ply (an older run's mesh is removed when there is none now).
void WriteMeshes(const fs::path& dir, const Reconstruction& rec, const DenseResult* dense,
                 ReconstructResult& result) {
  ColoredMesh sparse;
  for (const Track& t : rec.tracks) {
    if (!t.triangulated) continue;
    sparse.positions.push_back(t.xyz);
    sparse.colors.push_back(t.color);
  }
  WritePly(dir / "sparse.ply", sparse);
  if (dense && !dense->mesh.triangles.empty()) {
    WritePly(dir / "mesh.ply", dense->mesh);
    result.mesh_vertices = static_cast<int>(dense->mesh.num_vertices());
    result.mesh_faces = static_cast<int>(dense->mesh.num_triangles());
  } else {
    std::error_code ec;
    fs::remove(dir / "mesh.ply", ec);  // never leave an older run's mesh
  }
}

}  // namespace

ReconstructResult RunReconstruct(const ReconstructOptions& options) {
  options.Check();
  const auto t_all = Clock::now();
  ReconstructResult result;
  result.input = options.input;
  result.sfm_backend = options.sfm_backend;
  std::error_code ec;
  if (!fs::exists(options.input, ec))
    throw FileError(options.input, "no such video or image folder");
  RemoveOnFailure cleanup;
  if (!fs::exists(options.out_dir, ec)) cleanup.dir = options.out_dir;
  fs::create_directories(options.out_dir, ec);
  if (ec) throw FileError(options.out_dir, "cannot create the output folder: " + ec.message());

  auto t0 = Clock::now();
  FrameSet set = ListFrames(options);
  CheckGivenIntrinsics(options, set);
  const int n = static_cast<int>(set.frames.size());
  result.frames_in = n;
  result.seconds["frames"] = Since(t0);

  t0 = Clock::now();
  const Plan plan = MakePlan(options, n);
  Detections detections = DetectInFrames(options, plan, set);
  result.seconds["features"] = Since(t0);
  const FrameCameras k = StartingCameras(options, set, detections, result);

  t0 = Clock::now();
  std::vector<PairMatches> pairs;
  if (!plan.use_colmap) {
    pairs = MatchFrames(detections.features, k, plan.matching, options.threads);
    if (pairs.empty()) {
      throw FileError(options.input,
                      "no two frames share enough matching features: frames without overlap?");
    }
  }
  result.seconds["matching"] = Since(t0);

  t0 = Clock::now();
  ScaledModel model = SolveScaledModel(options, plan, set.frames, detections, pairs, k, result);
  // The features and matches are done with: the dense surface's peak is the run's.
  detections = Detections{};
  pairs = std::vector<PairMatches>{};
  ReturnFreedMemory();
  result.seconds["sfm"] = Since(t0) - model.scale_seconds;
  result.seconds["bundle_adjustment"] = model.stats.bundle_seconds;
  result.frames_registered = model.rec.NumRegistered();
  WarnUnregistered(model.rec, set.frames, result);
  if (plan.want_markers) {
    model.rec.Transform(
        Similarity3{model.mm_per_unit, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
  }
  result.seconds["scale"] = model.scale_seconds;

  t0 = Clock::now();
  AlignModel(options, model, result);
  result.seconds["alignment"] = Since(t0);
  MeasureCameraHeights(options, model.rec, result);

  if (options.await_colors) {
    options.await_colors();
    MatchColors(options, set);
  }
  t0 = Clock::now();
  std::optional<DenseResult> dense;
  if (options.dense) dense = BuildDense(options, set, model, result);
  result.seconds["dense"] = Since(t0);

  t0 = Clock::now();
  const Reconstruction& rec = model.rec;
  result.cameras = rec.cameras;
  result.frames = set.frames;
  result.orientation = set.orientation;
  result.cam_from_world = rec.cam_from_world;
  result.mean_reprojection_px = rec.MeanReprojectionError(&result.observations);
  result.points = rec.NumPoints();
  for (const TriangulatedMarker& m : model.markers) {
    result.markers.push_back({m.id, m.views, m.corners});
  }
  result.starting_pair_i = model.stats.init_i;
  result.starting_pair_j = model.stats.init_j;
  result.bundle_adjustments = model.stats.bundle_runs;
  WriteMeshes(options.out_dir, rec, dense ? &*dense : nullptr, result);
  result.seconds["write"] = Since(t0);
  result.seconds["total"] = Since(t_all);
  // recon.json last: its presence means the stage finished.
  WriteReconstructResult(options.out_dir, result);
  return result;
}

}  // namespace jointdq::reconstruct
