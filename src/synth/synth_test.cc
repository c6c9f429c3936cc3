// Tests of the synthesizer: geometry invariants, ground-truth contract, determinism, markers.
#include "synth/synth.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/camera_json.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "quantify/quantify.h"
#include "synth/camera.h"
#include "synth/camera_effects.h"
#include "synth/ground_truth.h"
#include "synth/mask_eval.h"
#include "synth/renderer.h"
#include "synth/scene.h"
#include "synth/sweep_record.h"

namespace jointdq::synth {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("jointdq_synth_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadAll(p)); }

SynthOptions SmallOptions(const fs::path& out) {
  SynthOptions o;
  o.out_dir = out;
  o.seed = 7;
  o.frames = 3;
  o.width = 320;
  o.height = 180;
  o.surface = SurfaceChoice::kParking;
  return o;
}

TEST(SynthCamera, LookAtPoseSeesTargetAtPrincipalPoint) {
  const CameraIntrinsics k = PhoneIntrinsics(640, 360);
  const Eigen::Vector3d target(120, -30, 0);
  const Pose pose = LookAtPose(target, 400, 0.3, 1.0, 0.2, 0.1);
  EXPECT_NEAR(CameraCenter(pose).z(), 400, 1e-9);
  const Eigen::Vector2d uv = k.Project(pose * target);
  EXPECT_NEAR(uv.x(), k.cx, 1e-6);
  EXPECT_NEAR(uv.y(), k.cy, 1e-6);
}

TEST(SynthCamera, AWeavingSweepCrossesTheJoint) {
  TrajectoryOptions o;
  const std::vector<Pose> along = HandheldTrajectory(7205, o);
  o.weave_mm = 150;
  const std::vector<Pose> weave = HandheldTrajectory(7205, o);
  ASSERT_EQ(along.size(), weave.size());
  double lo = 0, hi = 0;
  for (size_t k = 0; k < along.size(); ++k) {
    // The same sweep but for the weave across the joint: x and height unchanged.
    EXPECT_NEAR(CameraCenter(along[k]).x(), CameraCenter(weave[k]).x(), 1e-9);
    EXPECT_NEAR(CameraCenter(along[k]).z(), CameraCenter(weave[k]).z(), 1e-9);
    const double dy = CameraCenter(weave[k]).y() - CameraCenter(along[k]).y();
    lo = std::min(lo, dy);
    hi = std::max(hi, dy);
  }
  EXPECT_NEAR(hi, 150, 5);  // to either side of the joint
  EXPECT_NEAR(lo, -150, 5);
}

// A one-sided sweep: every camera stands the given distance to one side of the joint and its
// optical axis still meets the slab near the joint.
TEST(SynthCamera, AOneSidedSweepLooksBackAtTheJoint) {
  for (double side : {250.0, -250.0}) {
    TrajectoryOptions o;
    o.side_mm = side;
    for (const Pose& pose : HandheldTrajectory(7210, o)) {
      const Pose world_from_cam = pose.inverse();
      const Eigen::Vector3d c = world_from_cam.translation();
      const Eigen::Vector3d forward = world_from_cam.linear().col(2);
      const Eigen::Vector3d hit = c - forward * (c.z() / forward.z());
      EXPECT_GT(c.y() * side, 0) << side;                      // on its side
      EXPECT_NEAR(c.y() - hit.y(), side, 0.12 * 250) << side;  // about side_mm away
      EXPECT_LT(std::abs(hit.y()), 0.2 * o.max_height_mm);     // looking at the joint
    }
  }
  TrajectoryOptions bad;
  bad.side_mm = 500;
  EXPECT_THROW((void)HandheldTrajectory(1, bad), InputError);
}

TEST(SynthRenderer, RayHitsFlatSlabWhereThePlaneIs) {
  SceneRandomOptions so;
  so.surface = Surface::kSidewalk;
  so.domain = Box2{-50, -50, 50, 50};
  so.cell_mm = 1.0;
  SceneSpec spec = RandomSceneSpec(3, so);
  spec.spalls.clear();
  spec.blobs.clear();
  spec.lines.clear();
  Scene scene;
  scene.spec = spec;
  scene.cell_mm = 1.0;
  scene.x0_mm = -50;
  scene.y0_mm = -50;
  scene.nx = scene.ny = 101;
  BuildGeometry(scene);
  const Eigen::Vector3d o(20, 30, 300);
  const Eigen::Vector3d target(-25, 25, 0);  // on the slab, clear of the groove
  const RayHit hit = CastRay(scene, o, target - o);
  ASSERT_TRUE(hit.in_domain);
  const Eigen::Vector3d p = o + hit.t * (target - o);
  EXPECT_NEAR(p.x(), -25, 0.05);
  EXPECT_NEAR(p.y(), 25, 0.05);
  EXPECT_NEAR(p.z(), 0, 0.3);  // surface relief only
  // A ray into the groove reaches its bottom (or a wall).
  const RayHit groove = CastRay(scene, Eigen::Vector3d(0, 0, 300), Eigen::Vector3d(0, 0, -1));
  ASSERT_TRUE(groove.in_domain);
  EXPECT_GT(groove.t, 300 + 20);
}

TEST(SynthScene, ExtraStainsAddOnlyStains) {
  SceneRandomOptions so;
  so.domain = Box2{-300, -300, 300, 300};
  const SceneSpec plain = RandomSceneSpec(11, so);
  so.extra_stains = 6;
  const SceneSpec stained = RandomSceneSpec(11, so);
  // The same scene with six more stains: nothing else drawn differently.
  ASSERT_EQ(stained.blobs.size(), plain.blobs.size() + 6);
  ASSERT_EQ(stained.spalls.size(), plain.spalls.size());
  for (size_t k = 0; k < plain.blobs.size(); ++k) {
    EXPECT_EQ(stained.blobs[k].center_mm, plain.blobs[k].center_mm);
  }
  for (size_t k = plain.blobs.size(); k < stained.blobs.size(); ++k) {
    EXPECT_EQ(stained.blobs[k].kind, Blob::Kind::kStain);
    EXPECT_GE(stained.blobs[k].radius_mm, 8);
    EXPECT_LE(stained.blobs[k].radius_mm, 160);
  }
}

// The names `--surface` takes are the ones scene.json records.
TEST(SynthOptions, SurfaceChoicesRoundTripTheirNames) {
  for (const auto& [name, choice] : SurfaceChoicesByName()) {
    EXPECT_EQ(SurfaceChoiceName(choice), name);
    EXPECT_EQ(ParseSurfaceChoice(name), choice);
    const std::optional<Surface> fixed = FixedSurface(choice);
    EXPECT_EQ(fixed ? std::string(SurfaceName(*fixed)) : "random", name);
  }
  EXPECT_EQ(SurfaceChoicesByName().size(), 4u);
  try {
    (void)ParseSurfaceChoice("gravel");
    ADD_FAILURE() << "gravel was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--surface"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'gravel'"), std::string::npos) << e.what();
  }
}

TEST(SynthOptions, BadInputIsRejected) {
  SynthOptions o = SmallOptions(TempDir("bad"));
  o.width = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = SmallOptions(TempDir("bad"));
  o.frames = -1;
  EXPECT_THROW(o.Check(), InputError);
  o = SmallOptions(TempDir("bad"));
  o.max_height_mm = -5;
  EXPECT_THROW(o.Check(), InputError);
  o = SmallOptions(TempDir("bad"));
  o.extra_stains = -1;
  EXPECT_THROW(o.Check(), InputError);
  o = SmallOptions(TempDir("bad"));
  o.weave_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
  // An output folder that cannot be created: its would-be parent is a file.
  const fs::path file = TempDir("a-file");
  std::ofstream(file) << "not a folder";
  o = SmallOptions(file / "out");
  EXPECT_THROW(RunSynth(o), InputError);
  o = SmallOptions("/proc/jointdq_synth_out");
  EXPECT_THROW(RunSynth(o), InputError);
}

TEST(SynthOutput, SameSeedGivesIdenticalBytes) {
  const fs::path a = TempDir("det_a"), b = TempDir("det_b");
  SynthOptions o = SmallOptions(a);
  RunSynth(o);
  o.out_dir = b;
  o.threads = 1;  // nor does the thread count change a byte
  RunSynth(o);
  o.threads = 2;
  size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(ReadAll(entry.path()), ReadAll(b / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 2u * 3u + 4u);  // images, masks, scene.json, gt_mesh.ply, VIA, COCO
  // Another seed gives another scene.
  o.out_dir = TempDir("det_c");
  o.seed = 8;
  RunSynth(o);
  EXPECT_NE(ReadAll(a / "images/0000.png"), ReadAll(o.out_dir / "images/0000.png"));
}

// SweepMatches compares scene.json's surface name with the option's. A kRandom sweep records
// the surface it drew, so it never matches and is rendered again.
TEST(SynthOutput, SweepMatchesOnlyTheOptionsItWasRenderedWith) {
  const SynthOptions o = SmallOptions(TempDir("matches"));
  EXPECT_FALSE(SweepMatches(o));
  RunSynth(o);
  EXPECT_TRUE(SweepMatches(o));
  EXPECT_EQ(ReadSweepRecord(o.out_dir).surface, "parking");
  SynthOptions other = o;
  other.surface = SurfaceChoice::kJpcp;
  EXPECT_FALSE(SweepMatches(other));
  other.surface = SurfaceChoice::kRandom;
  EXPECT_FALSE(SweepMatches(other));
  other = o;
  other.seed = o.seed + 1;
  EXPECT_FALSE(SweepMatches(other));
  other = o;
  other.frames = o.frames + 1;
  EXPECT_FALSE(SweepMatches(other));
  other = o;
  other.video = true;  // and there is no video.mp4
  EXPECT_FALSE(SweepMatches(other));
}

TEST(SynthOutput, GroundTruthMatchesQuantifyAndMasks) {
  const fs::path out = TempDir("gt");
  SynthOptions o = SmallOptions(out);
  o.seed = 11;
  o.frames = 4;
  o.width = 480;
  o.height = 270;
  o.min_height_mm = 250;
  o.max_height_mm = 350;
  RunSynth(o);
  const nlohmann::json scene = ReadJson(out / "scene.json");
  EXPECT_EQ(scene["units"], "mm");
  EXPECT_EQ(scene["surface"], "parking");
  const ColoredMesh mesh = ReadMesh(out / "gt_mesh.ply");
  const quantify::QuantifyResult q = quantify::Quantify(mesh, quantify::QuantifyOptions{});
  const double truth = scene["ground_truth"]["damage_area_mm2"];
  ASSERT_GT(truth, 0.0);
  EXPECT_NEAR(q.damage_area_mm2, truth, 1e-6 * truth);
  EXPECT_NEAR(q.jdi_percent, scene["ground_truth"]["jdi_percent"].get<double>(), 1e-6);
  EXPECT_EQ(q.regions.size(), scene["ground_truth"]["spalls"].size());

  const CameraIntrinsics k = IntrinsicsFromJson(scene["intrinsics"]);
  double iou_sum = 0;
  size_t damage_px = 0;
  for (const auto& frame : scene["frames"]) {
    const cv::Mat mask =
        cv::imread((out / frame["mask"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(mask.type(), CV_8U);
    std::vector<std::uint8_t> rendered(mask.begin<std::uint8_t>(), mask.end<std::uint8_t>());
    const auto projected =
        ProjectDamageMask(mesh, q.face_is_damage, k, PoseFromJson(frame["cam_from_world"]));
    iou_sum += MaskIoU(rendered, projected);
    damage_px += cv::countNonZero(mask);
  }
  EXPECT_GT(damage_px, 0u);
  EXPECT_GE(iou_sum / scene["frames"].size(), 0.95);
}

TEST(SynthOutput, MarkersAreDetectedAtTheirProjectedCorners) {
  const fs::path out = TempDir("markers");
  SynthOptions o = SmallOptions(out);
  o.seed = 5;
  o.frames = 4;
  o.width = 960;
  o.height = 540;
  o.markers = true;
  o.min_height_mm = 300;
  o.max_height_mm = 380;
  o.max_tilt_deg = 15;
  o.motion_blur = false;  // blur of several pixels moves edges by more than the 1 px target
  RunSynth(o);
  const nlohmann::json scene = ReadJson(out / "scene.json");
  ASSERT_EQ(scene["markers"].size(), 4u);
  const CameraIntrinsics k = IntrinsicsFromJson(scene["intrinsics"]);
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  int matched = 0, expected = 0;
  double worst_px = 0;
  for (const auto& frame : scene["frames"]) {
    const cv::Mat img = cv::imread((out / frame["image"].get<std::string>()).string());
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(img, dict, corners, ids, params);
    const Pose pose = PoseFromJson(frame["cam_from_world"]);
    for (const auto& m : scene["markers"]) {
      std::vector<Eigen::Vector2d> projected;
      bool inside = true;
      for (const auto& c : m["corners_world"]) {
        const Eigen::Vector2d uv = k.Project(pose * Eigen::Vector3d(c[0], c[1], c[2]));
        inside =
            inside && uv.x() > 20 && uv.y() > 20 && uv.x() < k.width - 20 && uv.y() < k.height - 20;
        projected.push_back(uv);
      }
      if (!inside) continue;
      ++expected;
      for (size_t d = 0; d < ids.size(); ++d) {
        if (ids[d] != m["id"].get<int>()) continue;
        ++matched;
        for (int c = 0; c < 4; ++c) {
          const double e =
              std::hypot(corners[d][c].x - projected[c].x(), corners[d][c].y - projected[c].y());
          worst_px = std::max(worst_px, e);
          if (getenv("JOINTDQ_VERBOSE")) {
            printf("marker %d corner %d det %.2f %.2f proj %.2f %.2f err %.3f\n", ids[d], c,
                   corners[d][c].x, corners[d][c].y, projected[c].x(), projected[c].y(), e);
          }
        }
      }
    }
  }
  ASSERT_GT(expected, 0);
  EXPECT_EQ(matched, expected);
  EXPECT_LT(worst_px, 1.0);
}

TEST(SynthOutput, DatasetWritesIndependentFrames) {
  const fs::path out = TempDir("dataset");
  SynthOptions o = SmallOptions(out);
  o.surface = SurfaceChoice::kRandom;
  o.dataset = 3;
  RunSynth(o);
  const nlohmann::json scene = ReadJson(out / "scene.json");
  EXPECT_EQ(scene["mode"], "dataset");
  ASSERT_EQ(scene["frames"].size(), 3u);
  for (const auto& f : scene["frames"]) {
    EXPECT_TRUE(fs::exists(out / f["image"].get<std::string>()));
    EXPECT_TRUE(fs::exists(out / f["mask"].get<std::string>()));
  }
  const nlohmann::json coco = ReadJson(out / "annotations.coco.json");
  EXPECT_EQ(coco["images"].size(), 3u);
}

// A dataset's samples render side by side, one per thread: two threads write the very bytes one
// thread writes, frames, masks, annotations and scene.json alike.
TEST(SynthOutput, DatasetIsTheSameOnOneThreadAndOnTwo) {
  std::vector<fs::path> outs;
  for (int threads : {1, 2}) {
    outs.push_back(TempDir("dataset_threads" + std::to_string(threads)));
    SynthOptions o = SmallOptions(outs.back());
    o.surface = SurfaceChoice::kRandom;
    o.dataset = 5;
    o.jpeg_quality = 0;
    o.threads = threads;
    RunSynth(o);
  }
  const nlohmann::json scene = ReadJson(outs[0] / "scene.json");
  ASSERT_EQ(scene["frames"].size(), 5u);
  std::vector<std::string> files = {"scene.json", "annotations.via.json", "annotations.coco.json"};
  for (const auto& f : scene["frames"]) {
    files.push_back(f["image"].get<std::string>());
    files.push_back(f["mask"].get<std::string>());
  }
  for (const std::string& f : files) {
    const std::string one = ReadAll(outs[0] / f);
    EXPECT_FALSE(one.empty()) << f;
    EXPECT_TRUE(one == ReadAll(outs[1] / f)) << f << " differs between one thread and two";
  }
}

// DrawDataset replays a dataset run: rendering its samples gives the files RunSynth wrote.
TEST(SynthOutput, DrawDatasetReplaysTheWrittenFrames) {
  const fs::path out = TempDir("dataset_replay");
  SynthOptions o = SmallOptions(out);
  o.surface = SurfaceChoice::kRandom;
  o.dataset = 2;
  o.jpeg_quality = 0;  // PNG only, so the bytes compare exactly
  RunSynth(o);
  const nlohmann::json scene = ReadJson(out / "scene.json");
  const std::vector<DatasetSample> samples = DrawDataset(o);
  ASSERT_EQ(samples.size(), 2u);
  for (size_t n = 0; n < samples.size(); ++n) {
    const nlohmann::json& f = scene["frames"][n];
    EXPECT_EQ(f["sample_seed"].get<std::uint64_t>(), samples[n].sample_seed);
    const Scene built = BuildScene(samples[n].scene);
    const RenderedFrame frame = Render(built, samples[n].intrinsics, samples[n].cam_from_world);
    const std::vector<std::uint8_t> rgb = ApplyCameraEffects(frame, samples[n].effects);
    cv::Mat written = cv::imread((out / f["image"].get<std::string>()).string(), cv::IMREAD_COLOR);
    cv::cvtColor(written, written, cv::COLOR_BGR2RGB);
    ASSERT_EQ(written.total() * 3, rgb.size());
    EXPECT_TRUE(std::equal(rgb.begin(), rgb.end(), written.data)) << "frame " << n;
    const cv::Mat mask =
        cv::imread((out / f["mask"].get<std::string>()).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(mask.total(), frame.mask.size());
    EXPECT_TRUE(std::equal(frame.mask.begin(), frame.mask.end(), mask.data)) << "frame " << n;
  }
}

TEST(SynthOptions, TrajectoryAndSceneOptionsAreChecked) {
  EXPECT_NO_THROW(TrajectoryOptions{}.Check());
  EXPECT_NO_THROW(SceneRandomOptions{}.Check());
  TrajectoryOptions t;
  t.max_height_mm = t.min_height_mm - 1;
  EXPECT_THROW(t.Check(), InputError);
  t = TrajectoryOptions{};
  t.max_tilt_deg = 95;
  EXPECT_THROW(t.Check(), InputError);
  SceneRandomOptions so;
  so.cell_mm = 0;
  EXPECT_THROW(so.Check(), InputError);
  so = SceneRandomOptions{};
  so.extra_stains = -2;
  EXPECT_THROW(so.Check(), InputError);
}

}  // namespace
}  // namespace jointdq::synth
