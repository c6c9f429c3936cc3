// reconstruct_eval: jointdq's built-in structure from motion against ground truth.
//
//   reconstruct_eval synth SYNTH_DIR OUT_DIR [--sfm builtin|colmap] [--max-image-size N]
//                    [--features N] [--threads T]
//       runs RunReconstruct on SYNTH_DIR/images with the true intrinsics and per-id marker sizes
//       of scene.json, then reports frames registered, camera position RMS (mm) and rotation
//       error (deg) after a similarity alignment to scene.json, the metric scale error (the
//       similarity's scale - 1), marker corner RMS, mean reprojection error and time per step.
//       With a mesh, also the surface distance of mesh.ply to gt_mesh.ply after the same
//       similarity: accuracy (every mesh vertex over the ground truth's extent to the true
//       surface; median, 90th percentile) and completeness (true vertices in the mesh's extent
//       within 1 mm of the mesh).
//   reconstruct_eval dense SYNTH_DIR RECON_DIR [--cell C] [--sweep-views N] [--window W]
//       only the dense stage, from RECON_DIR's cameras.json and sparse.ply (a finished run),
//       with the surface distance as above (for tuning the sweep without re-running SfM).
//   reconstruct_eval compare SYNTH_DIR OUT_DIR [options]
//       the synth evaluation with the built-in SfM and with --sfm colmap on the same frames, and
//       the speed ratio of the sparse stage.
//   reconstruct_eval markers SYNTH_DIR
//       marker corner detection against the projected ground truth (px).
//   reconstruct_eval photos IMAGE_DIR K_FILE OUT_DIR [--max-image-size N] [--features N]
//       real photographs: frames registered and mean reprojection error.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/camera_json.h"
#include "core/error.h"
#include "io/ply_reader.h"
#include "io/ply_writer.h"
#include "metrics/surface_distance.h"
#include "quantify/quantify.h"
#include "reconstruct/dense.h"
#include "reconstruct/geometry.h"
#include "reconstruct/joint_line.h"
#include "reconstruct/markers.h"
#include "reconstruct/reconstruct.h"

namespace fs = std::filesystem;
using namespace jointdq;
using namespace jointdq::reconstruct;

namespace {

void ParseCommon(int argc, char** argv, int first, ReconstructOptions& o) {
  for (int a = first; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    const double v = std::atof(argv[a + 1]);
    if (k == "--sfm") {
      o.sfm_backend = ParseSfmBackend(argv[a + 1]);
    } else if (k == "--max-image-size") {
      o.features.max_image_size = static_cast<int>(v);
    } else if (k == "--features") {
      o.features.max_features = static_cast<int>(v);
      o.exhaustive_features = static_cast<int>(v);
    } else if (k == "--threads") {
      o.threads = static_cast<int>(v);
    } else if (k == "--marker-spread") {
      o.marker_max_spread = v;
    } else if (k == "--exhaustive-up-to") {
      o.exhaustive_up_to = static_cast<int>(v);
    } else if (k == "--window") {
      o.matching.window = static_cast<int>(v);
    } else if (k == "--no-dense") {
      o.dense = v == 0;
    } else if (k == "--colors") {
      o.colors_dir = argv[a + 1];
    } else if (k == "--probability") {
      o.probability_dir = argv[a + 1];
    } else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      std::exit(2);
    }
  }
}

// Similarity from the reconstruction's world to the truth's, fitted on camera centres plus a
// point 100 mm along each optical axis (camera centres on a nearly straight path leave the roll
// about the path free).
Similarity3 AlignToTruth(const std::vector<std::optional<Pose>>& cam_from_world,
                         const nlohmann::json& scene) {
  std::vector<Eigen::Vector3d> got, truth;
  std::vector<int> index;
  for (size_t f = 0; f < cam_from_world.size(); ++f) {
    if (!cam_from_world[f]) continue;
    got.push_back(CameraCenter(*cam_from_world[f]));
    truth.push_back(CameraCenter(PoseFromJson(scene["frames"][f]["cam_from_world"])));
    index.push_back(static_cast<int>(f));
  }
  const Similarity3 s0 = EstimateSimilarity(got, truth);
  std::vector<Eigen::Vector3d> got_ax = got, truth_ax = truth;
  for (size_t i = 0; i < got.size(); ++i) {
    got_ax.push_back(got[i] +
                     (100 / s0.scale) * cam_from_world[index[i]]->linear().row(2).transpose());
    truth_ax.push_back(
        truth[i] +
        100 *
            PoseFromJson(scene["frames"][index[i]]["cam_from_world"]).linear().row(2).transpose());
  }
  return EstimateSimilarity(got_ax, truth_ax);
}

// Surface distance of `mesh` (reconstruction world) to dir/gt_mesh.ply through `s`.
void EvaluateSurface(const jointdq::ColoredMesh& mesh, const Similarity3& s, const fs::path& dir) {
  using namespace jointdq;
  const ColoredMesh gt = ReadPly(dir / "gt_mesh.ply");
  const MeshDistance to_gt(gt, 10.0);
  ColoredMesh aligned = mesh;
  for (auto& p : aligned.positions) p = s.Apply(p);
  std::vector<double> accuracy;
  const double inset = 2.0;
  for (const auto& p : aligned.positions) {
    if (p.x() < to_gt.lower().x() + inset || p.x() > to_gt.upper().x() - inset ||
        p.y() < to_gt.lower().y() + inset || p.y() > to_gt.upper().y() - inset) {
      continue;
    }
    accuracy.push_back(to_gt.Distance(p));
  }
  const DistanceSummary a = Summarize(accuracy);
  const MeshDistance to_mesh(aligned, 10.0);
  std::vector<double> completeness;
  for (size_t i = 0; i < gt.positions.size(); i += 3) {
    const auto& p = gt.positions[i];
    if (p.x() < to_mesh.lower().x() + inset || p.x() > to_mesh.upper().x() - inset ||
        p.y() < to_mesh.lower().y() + inset || p.y() > to_mesh.upper().y() - inset) {
      continue;
    }
    completeness.push_back(to_mesh.Distance(p));
  }
  int within = 0;
  for (double d : completeness) within += d <= 1.0;
  const DistanceSummary c = Summarize(completeness);
  std::printf("mesh: %zu vertices, %zu faces\n", mesh.num_vertices(), mesh.num_triangles());
  std::printf(
      "surface accuracy (mesh -> truth, %d vertices): median %.3f mm, p90 %.3f mm, mean %.3f mm\n",
      a.count, a.median, a.p90, a.mean);
  std::printf(
      "surface completeness (truth -> mesh, %d vertices): %.1f %% within 1 mm, median %.3f mm, "
      "p90 %.3f mm\n",
      c.count, c.count ? 100.0 * within / c.count : 0.0, c.median, c.p90);
}

int Dense(int argc, char** argv) {
  const fs::path dir = argv[2], recon_dir = argv[3];
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(dir / "scene.json"));
  const nlohmann::json cams = nlohmann::json::parse(std::ifstream(recon_dir / "cameras.json"));
  DenseInput in;
  const CameraIntrinsics k = ReadIntrinsicsFile(recon_dir / "cameras.json");
  std::map<std::string, Pose> by_image;
  for (const auto& f : cams["frames"]) {
    by_image[fs::path(f["image"].get<std::string>()).filename().string()] =
        PoseFromJson(f["cam_from_world"]);
  }
  for (const auto& f : scene["frames"]) {
    const fs::path image = dir / f["image"].get<std::string>();
    in.frames.push_back(image);
    auto it = by_image.find(image.filename().string());
    in.cam_from_world.push_back(it == by_image.end() ? std::optional<Pose>() : it->second);
  }
  in.cameras = FrameCameras::One(k, static_cast<int>(in.frames.size()));
  for (const auto& p : jointdq::ReadPly(recon_dir / "sparse.ply").positions) {
    in.sparse_points.push_back(p);
  }
  DenseOptions o;
  o.band = 100;
  o.max_depth = 60;
  for (int a = 4; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    const double v = std::atof(argv[a + 1]);
    if (k == "--cell")
      o.cell = v;
    else if (k == "--sweep-views")
      o.sweep_views = static_cast<int>(v);
    else if (k == "--window")
      o.window = static_cast<int>(v);
    else if (k == "--min-ncc")
      o.min_ncc = v;
    else if (k == "--image-size")
      o.sweep_image_size = static_cast<int>(v);
    else if (k == "--z-step")
      o.z_step = v;
    else if (k == "--threads")
      o.threads = static_cast<int>(v);
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const DenseResult r = BuildDenseSurface(in, o);
  std::printf(
      "dense: cell %.3f, grid %dx%d, z %.1f..%.1f step %.3f, %d valid + %d filled cells, "
      "%d sweep views, %d colour views, %.1f s (",
      r.cell, r.grid_width, r.grid_height, r.z_min, r.z_max, r.z_step, r.valid_cells,
      r.filled_cells, r.sweep_views, r.color_views,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  for (const auto& [k, v] : r.seconds) std::printf(" %s %.2f", k.c_str(), v);
  std::printf(" )\n");
  if (!r.warning.empty()) std::printf("warning: %s\n", r.warning.c_str());
  if (r.mesh.triangles.empty()) return 1;
  const Similarity3 truth_from_recon = AlignToTruth(in.cam_from_world, scene);
  EvaluateSurface(r.mesh, truth_from_recon, dir);
  const JointLine line = DetectJointLine(r, 3.0, 12.0);
  if (line.found) {
    const Eigen::Vector3d a = truth_from_recon.Apply(Eigen::Vector3d(0, line.offset, 0));
    const Eigen::Vector3d b =
        truth_from_recon.Apply(Eigen::Vector3d(500, 500 * line.slope + line.offset, 0));
    std::printf(
        "joint line: %d of %d columns, in the truth's frame from y %.2f to %.2f mm over "
        "x %.0f..%.0f\n",
        line.support, line.candidates, a.y(), b.y(), a.x(), b.x());
  } else {
    std::printf("joint line: not found (%d candidate columns)\n", line.candidates);
  }
  jointdq::WritePly(recon_dir / "mesh_eval.ply", r.mesh);
  cv::Mat h8, s8;
  cv::Mat h = r.height.clone();
  cv::patchNaNs(h, 10);
  h.convertTo(h8, CV_8U, 255.0 / 40, 255.0 * 35 / 40);  // -35..+5 mm
  r.score.convertTo(s8, CV_8U, 255, 0);
  cv::imwrite((recon_dir / "dense_height.png").string(), h8);
  cv::imwrite((recon_dir / "dense_score.png").string(), s8);
  return 0;
}

void PrintTimes(const ReconstructResult& r) {
  std::printf("time (s):");
  for (const auto& [step, s] : r.seconds) std::printf(" %s %.2f", step.c_str(), s);
  std::printf("\n");
}

int Synth(int argc, char** argv, const char* backend = nullptr, const fs::path& out = {},
          ReconstructResult* result = nullptr) {
  const fs::path dir = argv[2];
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(dir / "scene.json"));
  ReconstructOptions o;
  o.input = dir / "images";
  o.out_dir = out.empty() ? fs::path(argv[3]) : out;
  o.intrinsics = ReadIntrinsicsFile(dir / "scene.json");
  for (const auto& m : scene["markers"]) {
    o.marker_mm_by_id[m["id"].get<int>()] = m["size_mm"].get<double>();
  }
  ParseCommon(argc, argv, 4, o);
  if (o.colors_dir == "truth") {
    // Perfect 2D segmentation: the true masks painted red into the frames, and the masks as
    // probability maps. What the 3D stage itself loses of the damage.
    o.colors_dir = o.out_dir / "truth_colored";
    o.probability_dir = dir / "masks";
    fs::create_directories(o.colors_dir);
    for (const auto& f : scene["frames"]) {
      cv::Mat image = cv::imread((dir / f["image"].get<std::string>()).string());
      const cv::Mat mask =
          cv::imread((dir / f["mask"].get<std::string>()).string(), cv::IMREAD_GRAYSCALE);
      image.setTo(cv::Scalar(0, 0, 255), mask > 127);
      cv::imwrite((o.colors_dir / fs::path(f["image"].get<std::string>()).filename()).string(),
                  image);
    }
  }
  if (backend) o.sfm_backend = ParseSfmBackend(backend);
  const ReconstructResult r = RunReconstruct(o);
  if (result) *result = r;
  std::printf("== %s\n", SfmBackendName(o.sfm_backend));

  std::vector<Eigen::Vector3d> got, truth;
  std::vector<int> index;
  for (size_t f = 0; f < r.frames.size(); ++f) {
    if (!r.cam_from_world[f]) continue;
    got.push_back(CameraCenter(*r.cam_from_world[f]));
    truth.push_back(CameraCenter(PoseFromJson(scene["frames"][f]["cam_from_world"])));
    index.push_back(static_cast<int>(f));
  }
  const Similarity3 s = AlignToTruth(r.cam_from_world, scene);
  double ss = 0, rot_sum = 0, rot_max = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    ss += (s.Apply(got[i]) - truth[i]).squaredNorm();
    const Pose aligned = s.ApplyToPose(*r.cam_from_world[index[i]]);
    const double d = RotationDifferenceDeg(
        aligned.linear(), PoseFromJson(scene["frames"][index[i]]["cam_from_world"]).linear());
    rot_sum += d;
    rot_max = std::max(rot_max, d);
  }
  // Marker corners of recon.json against corners_world, through the same similarity.
  const nlohmann::json recon = nlohmann::json::parse(std::ifstream(o.out_dir / "recon.json"));
  double css = 0;
  int cn = 0;
  for (const auto& m : recon["markers"]) {
    for (const auto& gt : scene["markers"]) {
      if (gt["id"] != m["id"]) continue;
      for (int c = 0; c < 4; ++c) {
        const Eigen::Vector3d p(m["corners_world"][c][0].get<double>(),
                                m["corners_world"][c][1].get<double>(),
                                m["corners_world"][c][2].get<double>());
        const Eigen::Vector3d q(gt["corners_world"][c][0].get<double>(),
                                gt["corners_world"][c][1].get<double>(),
                                gt["corners_world"][c][2].get<double>());
        css += (s.Apply(p) - q).squaredNorm();
        ++cn;
      }
    }
  }
  std::printf("frames registered: %d / %d\n", r.frames_registered, r.frames_in);
  std::printf("points: %d, mean reprojection error: %.3f px\n", r.points, r.mean_reprojection_px);
  std::printf("camera position RMS after similarity: %.3f mm\n", std::sqrt(ss / got.size()));
  std::printf("rotation error: mean %.4f deg, max %.4f deg\n", rot_sum / got.size(), rot_max);
  std::printf("scale: source %s, error %.3f %% (uncertainty %.3f %%)\n", r.scale_source.c_str(),
              100 * (s.scale - 1), 100 * r.scale_relative_uncertainty);
  std::printf("alignment: z axis vs truth %.3f deg\n",
              std::acos(std::clamp(s.rotation(2, 2), -1.0, 1.0)) * 180 / M_PI);
  {
    // The truth's joint runs along x with the groove at y = 0: compare our x axis and y = 0.
    const Eigen::Vector3d x_axis = s.rotation.col(0);
    const Eigen::Vector3d mid = s.Apply(Eigen::Vector3d(250 / s.scale, 0, 0));
    std::printf("joint line: x axis vs truth %.3f deg, y = 0 lies at truth y %.2f mm\n",
                std::atan2(x_axis.y(), x_axis.x()) * 180 / M_PI, mid.y());
  }
  if (cn > 0) std::printf("marker corners: %d, RMS %.3f mm\n", cn, std::sqrt(css / cn));
  std::printf("focal: %.2f px (true %.2f)\n", r.FirstCamera().fx,
              scene["intrinsics"]["fx"].get<double>());
  PrintTimes(r);
  if (fs::exists(o.out_dir / "mesh.ply")) {
    jointdq::ColoredMesh mesh = jointdq::ReadPly(o.out_dir / "mesh.ply");
    EvaluateSurface(mesh, s, dir);
    if (!o.colors_dir.empty()) {
      // Damage in 3D against the truth's area (the red rule on the colours; the fused
      // probability > 0.5 when there is one).
      const double truth = scene["ground_truth"]["damage_area_mm2"].get<double>();
      jointdq::quantify::QuantifyOptions qo;
      const double red = jointdq::quantify::Quantify(mesh, qo).damage_area_mm2;
      double fused = NAN;
      if (!mesh.damage.empty()) {
        for (size_t i = 0; i < mesh.colors.size(); ++i) {
          mesh.colors[i] =
              mesh.damage[i] > 0.5f ? jointdq::Rgb8{255, 0, 0} : jointdq::Rgb8{128, 128, 128};
        }
        fused = jointdq::quantify::Quantify(mesh, qo).damage_area_mm2;
      }
      std::printf(
          "damage area: truth %.1f mm2, red rule %.1f mm2 (%+.1f %%), fused "
          "probability %.1f mm2 (%+.1f %%)\n",
          truth, red, 100 * (red / truth - 1), fused, 100 * (fused / truth - 1));
    }
  }
  return 0;
}

// Marker corners found by DetectMarkers against the projected corners_world: mean error and
// mean outward offset (px; > 0 means the detected square is too large).
int Markers(char** argv) {
  const fs::path dir = argv[2];
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(dir / "scene.json"));
  const CameraIntrinsics k = ReadIntrinsicsFile(dir / "scene.json");
  double err = 0, outward = 0;
  int n = 0;
  for (size_t f = 0; f < scene["frames"].size(); ++f) {
    const cv::Mat bgr = cv::imread((dir / scene["frames"][f]["image"].get<std::string>()).string());
    const Pose pose = PoseFromJson(scene["frames"][f]["cam_from_world"]);
    for (const MarkerDetection& d : DetectMarkers(bgr, static_cast<int>(f))) {
      for (const auto& m : scene["markers"]) {
        if (m["id"].get<int>() != d.id) continue;
        std::array<Eigen::Vector2d, 4> proj;
        Eigen::Vector2d centre = Eigen::Vector2d::Zero();
        for (int c = 0; c < 4; ++c) {
          const Eigen::Vector3d w(m["corners_world"][c][0].get<double>(),
                                  m["corners_world"][c][1].get<double>(), 0.0);
          proj[c] = k.Project(pose * w);
          centre += proj[c] / 4;
        }
        for (int c = 0; c < 4; ++c) {
          err += (d.corners[c] - proj[c]).norm();
          outward += (d.corners[c] - proj[c]).dot((proj[c] - centre).normalized());
          ++n;
        }
      }
    }
  }
  std::printf("marker corners: %d, mean error %.3f px, mean outward offset %.3f px\n", n,
              n ? err / n : 0.0, n ? outward / n : 0.0);
  return 0;
}

// Both backends on the same frames, one after the other, and the speed ratio.
int Compare(int argc, char** argv) {
  ReconstructResult builtin, colmap;
  Synth(argc, argv, "builtin", fs::path(argv[3]) / "builtin", &builtin);
  Synth(argc, argv, "colmap", fs::path(argv[3]) / "colmap", &colmap);
  std::printf("registered: builtin %d, colmap %d of %d\n", builtin.frames_registered,
              colmap.frames_registered, builtin.frames_in);
  std::printf(
      "sparse stage (features + matching + sfm): builtin %.1f s, colmap %.1f s, "
      "builtin is %.1fx faster\n",
      builtin.seconds["features"] + builtin.seconds["matching"] + builtin.seconds["sfm"],
      colmap.seconds["features"] + colmap.seconds["matching"] + colmap.seconds["sfm"],
      (colmap.seconds["features"] + colmap.seconds["matching"] + colmap.seconds["sfm"]) /
          (builtin.seconds["features"] + builtin.seconds["matching"] + builtin.seconds["sfm"]));
  return 0;
}

int Photos(int argc, char** argv) {
  ReconstructOptions o;
  o.input = argv[2];
  o.intrinsics = ReadIntrinsicsFile(argv[3]);
  o.out_dir = argv[4];
  ParseCommon(argc, argv, 5, o);
  const ReconstructResult r = RunReconstruct(o);
  std::printf("frames registered: %d / %d\n", r.frames_registered, r.frames_in);
  std::printf("points: %d, mean reprojection error: %.3f px\n", r.points, r.mean_reprojection_px);
  std::printf("focal: %.2f px, k1 %.4f, k2 %.4f\n", r.FirstCamera().fx, r.FirstCamera().k1,
              r.FirstCamera().k2);
  PrintTimes(r);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 4 && std::strcmp(argv[1], "synth") == 0) return Synth(argc, argv);
    if (argc >= 4 && std::strcmp(argv[1], "compare") == 0) return Compare(argc, argv);
    if (argc >= 5 && std::strcmp(argv[1], "photos") == 0) return Photos(argc, argv);
    if (argc >= 3 && std::strcmp(argv[1], "markers") == 0) return Markers(argv);
    if (argc >= 4 && std::strcmp(argv[1], "dense") == 0) return Dense(argc, argv);
  } catch (const std::exception& e) {  // InputError, and unreadable or malformed JSON
    std::fprintf(stderr, "reconstruct_eval: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: reconstruct_eval synth SYNTH_DIR OUT_DIR [--max-image-size N] ...\n"
               "       reconstruct_eval photos IMAGE_DIR K_FILE OUT_DIR [...]\n");
  return 2;
}
