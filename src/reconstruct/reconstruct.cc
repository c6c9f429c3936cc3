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
  if (sfm_backend != "builtin" && sfm_backend != "colmap") {
    throw InputError("--sfm " + sfm_backend + ": expected builtin or colmap");
  }
  if (intrinsics && !(intrinsics->fx > 0 && intrinsics->fy > 0)) {
    throw InputError("--intrinsics: focal lengths must be positive");
  }
  if (!(band_mm >= 0) || !(max_depth_mm >= 0)) {
    throw InputError("--band-mm and --max-depth-mm must be >= 0");
  }
  if (!(max_camera_height_mm >= 0)) throw InputError("the camera height limit must be >= 0 mm");
  if (!dense && (!colors_dir.empty() || !probability_dir.empty())) {
    throw InputError("--colors and --probability need the dense surface (drop --no-dense)");
  }
  DenseOptions d = dense_options;
  d.threads = threads;
  d.Check();
}

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

nlohmann::json Matrix4Json(const Pose& p) {
  nlohmann::json rows = nlohmann::json::array();
  const Eigen::Matrix4d m = p.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

nlohmann::json IntrinsicsJson(const CameraIntrinsics& k) {
  return {{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy},
          {"cx", k.cx},       {"cy", k.cy},         {"k1", k.k1}, {"k2", k.k2}};
}

void Warn(ReconstructResult& r, const std::string& w) {
  spdlog::warn("reconstruct: {}", w);
  r.warnings.push_back(w);
}

}  // namespace

ReconstructResult RunReconstruct(const ReconstructOptions& options) {
  options.Check();
  const auto t_all = Clock::now();
  ReconstructResult result;
  std::error_code ec;
  if (!std::filesystem::exists(options.input, ec)) {
    throw FileError(options.input, "no such video or image folder");
  }
  // A folder this run creates is removed again when the run fails: bad input leaves nothing.
  struct RemoveOnFailure {
    std::filesystem::path dir;
    int exceptions = std::uncaught_exceptions();
    ~RemoveOnFailure() {
      std::error_code ignored;
      if (!dir.empty() && std::uncaught_exceptions() > exceptions) {
        std::filesystem::remove_all(dir, ignored);
      }
    }
  } cleanup;
  if (!std::filesystem::exists(options.out_dir, ec)) cleanup.dir = options.out_dir;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec) throw FileError(options.out_dir, "cannot create the output folder: " + ec.message());

  // Frames.
  auto t0 = Clock::now();
  std::vector<std::filesystem::path> frames;
  if (std::filesystem::is_directory(options.input)) {
    frames = ListImages(options.input);
  } else {
    frames = ExtractVideoKeyframes(options.input, options.out_dir / "frames", options.video);
  }
  result.frames_in = static_cast<int>(frames.size());
  if (result.frames_in < options.min_frames) {
    throw FileError(options.input,
                    fmt::format("{} frame{}, at least {} needed", result.frames_in,
                                result.frames_in == 1 ? "" : "s", options.min_frames));
  }
  // Colour-masked frames and probability maps, matched by stem, checked before the long steps.
  std::vector<std::filesystem::path> colors, probability;
  if (!options.colors_dir.empty())
    colors = MatchByStem(frames, options.colors_dir, "colour-masked");
  if (!options.probability_dir.empty()) {
    probability = MatchByStem(frames, options.probability_dir, "probability");
  }
  result.seconds["frames"] = Since(t0);

  // Features and markers, frame by frame (all frames must have the same size).
  t0 = Clock::now();
  const int n = result.frames_in;
  MatchOptions mo = options.matching;
  if (!mo.exhaustive && n <= options.exhaustive_up_to &&
      std::filesystem::is_directory(options.input)) {
    mo.exhaustive = true;  // a small photo set: unordered, match every pair
  }
  FeatureOptions fo = options.features;
  if (mo.exhaustive && options.exhaustive_features > 0) {
    fo.max_features = options.exhaustive_features;
  }
  std::vector<FrameFeatures> features(n);
  std::vector<std::vector<MarkerDetection>> markers(n);
  std::vector<cv::Size> sizes(n);
  const bool use_colmap = options.sfm_backend == "colmap";
  const bool want_markers = options.marker_mm > 0 || !options.marker_mm_by_id.empty();
  {
    std::optional<Progress> progress;
    if (!options.quiet) progress.emplace("features", n);
    std::atomic<int> done{0};
    std::mutex progress_mutex;
    ParallelFor(n, options.threads, [&](int f) {
      const cv::Mat bgr = cv::imread(frames[f].string(), cv::IMREAD_COLOR);
      if (bgr.empty()) throw FileError(frames[f], "cannot read the image");
      sizes[f] = bgr.size();
      if (!use_colmap) features[f] = ExtractFeatures(bgr, fo);
      if (want_markers) markers[f] = DetectMarkers(bgr, f);
      const int d = ++done;
      if (progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        progress->Update(d);
      }
    });
    if (progress) progress->Finish();
  }
  for (int f = 1; f < n; ++f) {
    if (sizes[f] != sizes[0]) {
      throw FileError(
          frames[f], fmt::format("is {}x{}, the first frame {}x{}: all frames must "
                                 "come from one camera at one size",
                                 sizes[f].width, sizes[f].height, sizes[0].width, sizes[0].height));
    }
  }
  int textured = 0;
  for (int f = 0; f < n; ++f) {
    if (static_cast<int>(features[f].keypoints.size()) >= options.matching.min_inliers) {
      ++textured;
    }
  }
  if (textured < 2 && !use_colmap) {
    throw FileError(options.input,
                    fmt::format("only {} of {} frames show enough texture to match (at least {} "
                                "features each): blank, blurred or over-exposed frames?",
                                textured, n, options.matching.min_inliers));
  }
  result.seconds["features"] = Since(t0);

  // Intrinsics at full resolution.
  std::string intrinsics_source = options.intrinsics ? "given" : "guessed";
  std::optional<ExifFocal> exif;
  if (!options.intrinsics) exif = FocalFromExif(frames[0], sizes[0].width, sizes[0].height);
  CameraIntrinsics k = options.intrinsics.value_or(
      exif ? exif->intrinsics : GuessIntrinsics(sizes[0].width, sizes[0].height));
  if (exif) intrinsics_source = "exif: " + exif->source;
  if (k.width == 0 || k.height == 0) {
    k.width = sizes[0].width;
    k.height = sizes[0].height;
  } else if (k.width != sizes[0].width || k.height != sizes[0].height) {
    // Intrinsics for another picture size of the same camera: rescale.
    const double f = static_cast<double>(sizes[0].width) / k.width;
    k = k.Scaled(f);
    k.width = sizes[0].width;
    k.height = sizes[0].height;
  }
  if (exif) {
    spdlog::info("reconstruct: focal length {:.0f} px from {} of {}, refined in bundle adjustment",
                 k.fx, exif->source, frames[0].filename().string());
  } else if (!options.intrinsics) {
    Warn(result, fmt::format("no intrinsics given and no EXIF focal length: focal length guessed "
                             "as {:.0f} px and refined in bundle adjustment",
                             k.fx));
  }

  // Matching.
  t0 = Clock::now();
  std::vector<PairMatches> pairs;
  if (!use_colmap) {
    pairs = MatchFrames(features, k, mo, options.threads);
    if (pairs.empty()) {
      throw FileError(options.input,
                      "no two frames share enough matching features: frames without overlap?");
    }
  }
  result.seconds["matching"] = Since(t0);

  // Structure from motion.
  t0 = Clock::now();
  SfmOptions so = options.sfm;
  so.threads = options.threads;
  if (options.intrinsics && !options.refine_given_intrinsics) {
    // Calibrated intrinsics stay fixed: on a nearly planar slab seen from above, focal length
    // and distance trade off and few frames cannot separate them.
    so.refine_focal = false;
    so.refine_distortion = false;
  }
  // Focal lengths bundle adjustment starts from: the EXIF or guessed one, then, when the scale
  // markers disagree on the resulting model (on a nearly planar slab a start far from the true
  // focal length can settle in a bent model: joint 7203 from 1.2 x 1920 px), others spread
  // around it. The first model whose markers agree is kept.
  std::vector<double> focal_starts = {k.fx};
  if (!options.intrinsics && !use_colmap && want_markers) {
    const double side = std::max(k.width, k.height);
    for (double m : {0.85, 1.0, 0.7, 1.5}) {
      if (std::abs(m * side - k.fx) > 0.05 * k.fx) focal_starts.push_back(m * side);
    }
  }
  SfmStats stats;
  Reconstruction rec;
  double mm_per_unit = 0;
  std::vector<MarkerDetection> all_markers;
  for (const auto& m : markers) all_markers.insert(all_markers.end(), m.begin(), m.end());
  std::vector<TriangulatedMarker> tri_markers;
  double scale_seconds = 0;
  double first_spread = 0;
  for (size_t attempt = 0; attempt < focal_starts.size(); ++attempt) {
    CameraIntrinsics k_start = k;
    k_start.fx = focal_starts[attempt];
    k_start.fy = k.fy * focal_starts[attempt] / k.fx;
    std::optional<Progress> sfm_progress;
    if (!options.quiet) {
      sfm_progress.emplace("structure from motion", n);
      so.on_registered = [&](int registered) { sfm_progress->Update(registered); };
    }
    SfmStats attempt_stats;
    if (use_colmap) {
      ColmapOptions co;
      co.exhaustive = mo.exhaustive;
      co.overlap = mo.window;
      co.max_image_size = options.features.max_image_size;
      co.threads = options.threads;
      std::optional<CameraIntrinsics> given;
      if (options.intrinsics) given = k;
      rec = RunColmapSfm(frames, given, options.out_dir / "colmap", co, &result.seconds);
    } else {
      rec = IncrementalSfm(features, pairs, k_start, so, &attempt_stats);
    }
    stats.bundle_seconds += attempt_stats.bundle_seconds;
    stats.bundle_runs += attempt_stats.bundle_runs;
    if (sfm_progress) {
      sfm_progress->Finish(fmt::format("{} of {} frames registered", rec.NumRegistered(), n));
    }
    // Metric scale. Only the markers' disagreement makes another start worth it; any other
    // problem with them (none seen twice) is reported at once.
    if (!want_markers) break;
    const auto t_scale = Clock::now();
    tri_markers = TriangulateMarkers(rec, all_markers);
    const bool last = attempt + 1 == focal_starts.size();
    const MarkerScale ms = ScaleFromMarkers(
        tri_markers, options.marker_mm, options.marker_mm_by_id,
        last ? options.marker_max_spread : std::numeric_limits<double>::infinity());
    scale_seconds += Since(t_scale);
    if (ms.max_relative_spread > options.marker_max_spread) {
      if (attempt == 0) first_spread = ms.max_relative_spread;
      continue;
    }
    mm_per_unit = ms.mm_per_unit;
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
  result.seconds["sfm"] = Since(t0) - scale_seconds;
  result.seconds["bundle_adjustment"] = stats.bundle_seconds;
  result.frames_registered = rec.NumRegistered();
  if (result.frames_registered < n) {
    std::string names;
    for (int f = 0; f < n && names.size() < 200; ++f) {
      if (!rec.cam_from_world[f])
        names += (names.empty() ? "" : ", ") + frames[f].filename().string();
    }
    Warn(result, fmt::format("{} of {} frames registered; not registered: {}",
                             result.frames_registered, n, names));
  }
  if (want_markers) {
    rec.Transform(Similarity3{mm_per_unit, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
  }
  result.seconds["scale"] = scale_seconds;

  // Slab alignment. Threshold: 1 mm when metric, else 0.2% of the median camera distance.
  t0 = Clock::now();
  AlignmentOptions ao;
  if (mm_per_unit == 0) {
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
  for (TriangulatedMarker& m : tri_markers) {
    for (auto& c : m.corners)
      c = align.world_from_model.Apply(mm_per_unit > 0 ? mm_per_unit * c : c);
  }
  if (mm_per_unit == 0 && options.assume_length_mm > 0) {
    double band = 1e30;
    const double length = ObservedJointLength(rec, ao.plane_threshold, band);
    if (length <= 0) throw InputError("--assume-length-mm: cannot measure the observed joint");
    mm_per_unit = options.assume_length_mm / length;
    rec.Transform(Similarity3{mm_per_unit, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
    result.scale_source = "assumed-length";
    result.scale_relative_uncertainty = 0.05;  // the observed length is a rough measure
  }
  if (mm_per_unit == 0) {
    result.scale_source = "none";
    Warn(result,
         "no metric scale: give --marker-mm (AprilTag tag36h11 markers in view) or "
         "--assume-length-mm; outputs are in arbitrary units, not mm");
  }
  result.mm_per_unit = mm_per_unit;
  result.seconds["alignment"] = Since(t0);
  {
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
    if (mm_per_unit > 0 && options.max_camera_height_mm > 0 &&
        result.camera_height_median > options.max_camera_height_mm) {
      Warn(result,
           fmt::format(
               "the camera was a median {:.0f} mm above the slab: from above {:.0f} mm "
               "each spall is fewer pixels and the damage beside the sawcut groove is "
               "under-measured (docs/validation.md, \"The camera's height\"); film from 300-500 mm",
               result.camera_height_median, options.max_camera_height_mm));
    }
  }

  // Dense surface.
  t0 = Clock::now();
  std::optional<DenseResult> dense;
  JointLine joint_line;
  std::string joint_method = align.joint_method;
  if (options.dense) {
    DenseInput di;
    di.intrinsics = rec.intrinsics;
    di.frames = frames;
    di.cam_from_world = rec.cam_from_world;
    for (const Track& t : rec.tracks) {
      if (t.triangulated) di.sparse_points.push_back(t.xyz);
    }
    di.colors = colors;
    di.probability = probability;
    DenseOptions dopt = options.dense_options;
    dopt.threads = options.threads;
    // The sweep covers a wider band: the groove line found in it turns the frame a little.
    double band = 0;
    if (mm_per_unit > 0) {
      band = dopt.band > 0 ? dopt.band : options.band_mm;
      if (band > 0) dopt.band = band + 40;
      if (dopt.max_depth == 0) dopt.max_depth = options.max_depth_mm;
    }
    std::optional<Progress> progress;
    if (!options.quiet) progress.emplace("dense surface", 1);
    dense = BuildDenseSurface(di, dopt);
    if (!dense->warning.empty()) Warn(result, dense->warning);
    if (!dense->mesh.triangles.empty()) {
      // x along the sawcut groove, y = 0 on it (groove: 5 mm below the slab when metric).
      // Sawcuts are a few mm wide (3-10 mm in synth); the groove or its sealant lies >= 3 mm low.
      joint_line = mm_per_unit > 0 ? DetectJointLine(*dense, 3.0, 12.0)
                                   : DetectJointLine(*dense, 6 * dense->cell, 24 * dense->cell);
      if (joint_line.found) {
        const double angle = std::atan(joint_line.slope);
        const Eigen::Matrix3d R =
            Eigen::AngleAxisd(-angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Vector3d on_line = R * Eigen::Vector3d(0, joint_line.offset, 0);
        const Similarity3 turn{1.0, R, Eigen::Vector3d(0, -on_line.y(), 0)};
        rec.Transform(turn);
        for (TriangulatedMarker& m : tri_markers) {
          for (auto& c : m.corners) c = turn.Apply(c);
        }
        for (auto& p : dense->mesh.positions) p = turn.Apply(p);
        joint_method = fmt::format(
            "sawcut groove in the dense surface ({} of {} grid columns, turned by {:.2f} deg)",
            joint_line.support, joint_line.candidates, angle * 180 / M_PI);
      } else {
        Warn(result,
             "no sawcut groove found in the dense surface: x follows the camera path instead");
      }
      if (band > 0) CropToBand(dense->mesh, band);
    }
    if (progress) {
      progress->Finish(fmt::format("{} vertices, {} faces", dense->mesh.num_vertices(),
                                   dense->mesh.num_triangles()));
    }
    for (const auto& [step, sec] : dense->seconds) result.seconds["dense_" + step] = sec;
  }
  result.seconds["dense"] = Since(t0);

  // Outputs.
  t0 = Clock::now();
  result.intrinsics = rec.intrinsics;
  result.frames = frames;
  result.cam_from_world = rec.cam_from_world;
  int count = 0;
  result.mean_reprojection_px = rec.MeanReprojectionError(&count);
  result.points = rec.NumPoints();
  const std::string units = mm_per_unit > 0 ? "mm" : "arbitrary";

  nlohmann::json cams;
  cams["format"] = "jointdq-cameras";
  cams["version"] = 1;
  cams["units"] = units;
  cams["intrinsics"] = IntrinsicsJson(rec.intrinsics);
  cams["frames"] = nlohmann::json::array();
  for (int f = 0; f < n; ++f) {
    if (!rec.cam_from_world[f]) continue;
    cams["frames"].push_back(
        {{"image", frames[f].string()}, {"cam_from_world", Matrix4Json(*rec.cam_from_world[f])}});
  }
  WriteTextFileAtomically(options.out_dir / "cameras.json", cams.dump(2) + "\n");

  ColoredMesh sparse;
  for (const Track& t : rec.tracks) {
    if (!t.triangulated) continue;
    sparse.positions.push_back(t.xyz);
    sparse.colors.push_back(t.color);
  }
  WritePly(options.out_dir / "sparse.ply", sparse);
  if (dense && !dense->mesh.triangles.empty()) {
    WritePly(options.out_dir / "mesh.ply", dense->mesh);
    result.mesh_vertices = static_cast<int>(dense->mesh.num_vertices());
    result.mesh_faces = static_cast<int>(dense->mesh.num_triangles());
  } else {
    std::filesystem::remove(options.out_dir / "mesh.ply", ec);  // never leave an older run's mesh
  }
  result.seconds["write"] = Since(t0);
  result.seconds["total"] = Since(t_all);

  nlohmann::json r;
  r["format"] = "jointdq-recon";
  r["version"] = 1;
  r["input"] = options.input.string();
  r["sfm"] = options.sfm_backend;
  r["units"] = units;
  r["frames_in"] = n;
  r["frames_registered"] = result.frames_registered;
  r["points"] = result.points;
  r["observations"] = count;
  r["mean_reprojection_error_px"] = result.mean_reprojection_px;
  r["intrinsics"] = IntrinsicsJson(rec.intrinsics);
  r["intrinsics_source"] = intrinsics_source;
  r["scale"] = {{"source", result.scale_source},
                {"mm_per_model_unit", mm_per_unit},
                {"relative_uncertainty", result.scale_relative_uncertainty}};
  nlohmann::json mj = nlohmann::json::array();
  for (const TriangulatedMarker& m : tri_markers) {
    nlohmann::json corners = nlohmann::json::array();
    for (const auto& c : m.corners) corners.push_back({c.x(), c.y(), c.z()});
    mj.push_back({{"id", m.id}, {"views", m.views}, {"corners_world", corners}});
  }
  r["markers"] = mj;
  r["alignment"] = {
      {"plane_inliers", align.plane_inliers},
      {"plane_rms",
       align.plane_rms *
           (mm_per_unit > 0 && result.scale_source == "assumed-length" ? mm_per_unit : 1.0)},
      {"joint_direction", joint_method},
      {"groove_width_mm", joint_line.found && mm_per_unit > 0 ? joint_line.width : 0.0}};
  if (dense) {
    r["dense"] = {{"mesh", result.mesh_faces > 0 ? "mesh.ply" : ""},
                  {"vertices", result.mesh_vertices},
                  {"faces", result.mesh_faces},
                  {"cell", dense->cell},
                  {"grid", {dense->grid_width, dense->grid_height}},
                  {"origin_xy", {dense->x0, dense->y0}},
                  {"z_range", {dense->z_min, dense->z_max}},
                  {"z_step", dense->z_step},
                  {"ncc_window", dense->window},
                  {"groove_ncc_window", dense->groove_window},
                  {"valid_cells", dense->valid_cells},
                  {"filled_cells", dense->filled_cells},
                  {"sweep_views", dense->sweep_views},
                  {"color_views", dense->color_views},
                  {"colors", colors.empty() ? "frames" : "colour-masked frames"},
                  {"damage", probability.empty() ? "none" : "probability maps"}};
  }
  r["camera_height"] = {{"median", result.camera_height_median},
                        {"min", result.camera_height_min},
                        {"max", result.camera_height_max}};
  r["starting_pair"] = {stats.init_i, stats.init_j};
  r["bundle_adjustments"] = stats.bundle_runs;
  r["seconds"] = result.seconds;
  r["warnings"] = result.warnings;
  WriteTextFileAtomically(options.out_dir / "recon.json", r.dump(2) + "\n");
  return result;
}

}  // namespace jointdq::reconstruct
