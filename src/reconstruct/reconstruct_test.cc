// End to end on frames rendered by jointdq synth (known poses, markers of known size), and the
// errors bad input must give.
#include "reconstruct/reconstruct.h"

#include <fcntl.h>
#include <fmt/core.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <exiv2/exiv2.hpp>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "core/camera_json.h"
#include "core/error.h"
#include "io/ply_reader.h"
#include "metrics/surface_distance.h"
#include "quantify/quantify.h"
#include "reconstruct/dense.h"
#include "reconstruct/geometry.h"
#include "synth/synth.h"

namespace jointdq::reconstruct {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("jointdq_reconstruct_test_" + name);
  fs::remove_all(p);
  return p;
}

// Frames 960x540 of a synthetic joint with markers, rendered once for all tests.
const fs::path& SynthDir() {
  static const fs::path dir = [] {
    // Each test runs in its own process (gtest_discover_tests): render once, reuse after.
    const fs::path d = fs::temp_directory_path() / "jointdq_reconstruct_test_synth_s11_960_video";
    // Tests may run in parallel processes: one renders, the others wait on the lock.
    const int lock = ::open((d.string() + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    if (lock >= 0) ::flock(lock, LOCK_EX);
    if (fs::exists(d / "scene.json")) {
      if (lock >= 0) ::close(lock);
      return d;
    }
    synth::SynthOptions o;
    o.out_dir = d;
    o.seed = 11;
    o.frames = 10;
    o.width = 960;
    o.height = 540;
    o.markers = true;
    o.threads = 2;
    o.jpeg_quality = 90;
    o.video = true;
    synth::RunSynth(o);
    if (lock >= 0) ::close(lock);  // releases the lock
    return d;
  }();
  return dir;
}

// The automatic matching window keeps about 3 mm of slab: 7 cells of the 0.33-0.46 mm cells of
// a sweep from 0.3-0.5 m, 5 cells of the 0.6-0.8 mm cells of one from 0.6-0.8 m; never 3 (too
// noisy) nor more than 7. An explicit window is used as given, and bad ones are refused.
TEST(DenseOptions, AutomaticWindowFollowsTheCellInMm) {
  for (double cell : {0.2, 0.334, 0.405, 0.462, 0.5})
    EXPECT_EQ(AutoWindowCells(cell, 3.0), 7) << cell;
  for (double cell : {0.52, 0.592, 0.667, 0.789, 1.5})
    EXPECT_EQ(AutoWindowCells(cell, 3.0), 5) << cell;
  EXPECT_EQ(AutoWindowCells(0.3, 1.0), 5);
  DenseOptions o;
  EXPECT_EQ(o.window, 0);
  EXPECT_NO_THROW(o.Check());
  o.window = 9;
  EXPECT_NO_THROW(o.Check());
  for (int bad : {1, 4, -3}) {
    o.window = bad;
    EXPECT_THROW(o.Check(), InputError) << bad;
  }
  o.window = 0;
  o.window_mm = 0;
  EXPECT_THROW(o.Check(), InputError);
  o.window_mm = 3.0;
  EXPECT_EQ(o.groove_window, 7);
  o.groove_window = 0;  // the matching window
  EXPECT_NO_THROW(o.Check());
  for (int bad : {1, 6, -7}) {
    o.groove_window = bad;
    EXPECT_THROW(o.Check(), InputError) << bad;
  }
}

TEST(Reconstruct, SyntheticJointIsMetricAndAligned) {
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(SynthDir() / "scene.json"));
  ReconstructOptions o;
  o.input = SynthDir() / "images";
  o.out_dir = TempDir("out");
  o.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");
  for (const auto& m : scene["markers"]) {
    o.marker_mm_by_id[m["id"].get<int>()] = m["size_mm"].get<double>();
  }
  o.quiet = true;
  o.exhaustive_up_to = 0;  // the sequential window, as for a video
  // Colour-masked frames (true damage painted red) and the true masks as probability maps.
  const fs::path colored = TempDir("colored");
  fs::create_directories(colored);
  for (const auto& f : scene["frames"]) {
    cv::Mat image = cv::imread((SynthDir() / f["image"].get<std::string>()).string());
    const cv::Mat mask =
        cv::imread((SynthDir() / f["mask"].get<std::string>()).string(), cv::IMREAD_GRAYSCALE);
    image.setTo(cv::Scalar(0, 0, 255), mask > 127);
    cv::imwrite((colored / fs::path(f["image"].get<std::string>()).filename()).string(), image);
  }
  o.colors_dir = colored;
  o.probability_dir = SynthDir() / "masks";
  const ReconstructResult r = RunReconstruct(o);
  EXPECT_GE(r.frames_registered, 10);
  EXPECT_LT(r.mean_reprojection_px, 1.0);
  EXPECT_EQ(r.scale_source, "markers");
  for (const char* f : {"cameras.json", "sparse.ply", "recon.json", "mesh.ply"}) {
    EXPECT_TRUE(fs::exists(o.out_dir / f)) << f;
  }
  // Camera centres against the truth: a rigid alignment (no scale) must fit to a few mm, and
  // the similarity's scale must be 1 within 1.5% (small frames, few marker pixels).
  const nlohmann::json cams = nlohmann::json::parse(std::ifstream(o.out_dir / "cameras.json"));
  EXPECT_EQ(cams["units"], "mm");
  std::vector<Eigen::Vector3d> got, truth;
  for (size_t f = 0; f < r.frames.size(); ++f) {
    if (!r.cam_from_world[f]) continue;
    got.push_back(CameraCenter(*r.cam_from_world[f]));
    truth.push_back(CameraCenter(PoseFromJson(scene["frames"][f]["cam_from_world"])));
    // z up and the slab at z = 0: the heights above the slab agree.
    EXPECT_NEAR(got.back().z(), truth.back().z(), 0.03 * truth.back().z());
  }
  const Similarity3 s = EstimateSimilarity(got, truth);
  EXPECT_NEAR(s.scale, 1.0, 0.015);
  // The cameras' median height is recorded, and from 300-500 mm it gives no warning.
  std::vector<double> truth_z;
  for (const auto& c : truth) truth_z.push_back(c.z());
  std::sort(truth_z.begin(), truth_z.end());
  EXPECT_NEAR(r.camera_height_median, truth_z[truth_z.size() / 2], 0.03 * truth_z.back());
  EXPECT_LE(r.camera_height_min, r.camera_height_median);
  EXPECT_GE(r.camera_height_max, r.camera_height_median);
  for (const std::string& w : r.warnings) EXPECT_EQ(w.find("above the slab"), std::string::npos);
  double ss = 0;
  for (size_t i = 0; i < got.size(); ++i) ss += (s.Apply(got[i]) - truth[i]).squaredNorm();
  EXPECT_LT(std::sqrt(ss / got.size()), 0.5);
  // Rotation of the alignment: only a turn about z (x may point either way along the joint
  // relative to the truth's origin, but z is up in both).
  EXPECT_GT(s.rotation(2, 2), 0.999);
  // x along the joint, found from the groove in the dense surface: within 0.5 degrees of the
  // truth's x, and y = 0 on the groove within 2.5 mm (the groove is 3-10 mm wide and seen
  // obliquely by these few frames).
  const nlohmann::json recon = nlohmann::json::parse(std::ifstream(o.out_dir / "recon.json"));
  EXPECT_GE(recon["bundle_adjustments"].get<int>(), 3);  // at least the three final rounds
  EXPECT_DOUBLE_EQ(recon["camera_height"]["median"].get<double>(), r.camera_height_median);
  // The matching window the cell called for is recorded.
  EXPECT_EQ(recon["dense"]["ncc_window"].get<int>(),
            AutoWindowCells(recon["dense"]["cell"].get<double>(), 3.0));
  // The groove is found in a height map of the default groove window, 7 cells.
  EXPECT_EQ(recon["dense"]["groove_ncc_window"].get<int>(), 7);
  EXPECT_NE(recon["alignment"]["joint_direction"].get<std::string>().find("sawcut groove"),
            std::string::npos);
  EXPECT_LT(std::abs(s.rotation(1, 0)), std::sin(0.5 * M_PI / 180));
  EXPECT_NEAR(s.Apply(Eigen::Vector3d(250, 0, 0)).y(), 0.0, 2.5);
  // The groove's measured opening (used to keep its walls out of the damage).
  const double groove_true_mm = scene["scene"]["groove_width_mm"].get<double>();
  const double groove_mm = recon["alignment"]["groove_width_mm"].get<double>();
  EXPECT_NEAR(groove_mm, groove_true_mm, 2.5) << "true " << groove_true_mm;

  // The dense surface against gt_mesh.ply: median and 90th percentile distances of the mesh's
  // vertices over the true surface (960x540 frames: looser than the 1080p benchmark).
  ColoredMesh mesh = ReadPly(o.out_dir / "mesh.ply");
  ASSERT_EQ(mesh.damage.size(), mesh.positions.size());
  const ColoredMesh gt = ReadPly(SynthDir() / "gt_mesh.ply");
  const MeshDistance to_gt(gt, 10.0);
  std::vector<double> d;
  for (const auto& p : mesh.positions) {
    const Eigen::Vector3d q = s.Apply(p);
    if (q.x() < to_gt.lower().x() + 2 || q.x() > to_gt.upper().x() - 2 ||
        q.y() < to_gt.lower().y() + 2 || q.y() > to_gt.upper().y() - 2) {
      continue;
    }
    d.push_back(to_gt.Distance(q));
  }
  const DistanceSummary ds = Summarize(d);
  EXPECT_GT(ds.count, 10000);
  EXPECT_LT(ds.median, 0.6);
  // 960x540 frames give cells over 0.5 mm and so the 5-cell matching window, a little noisier
  // (p90 2.06 mm) than 7 cells, which round off the relief at that cell size.
  EXPECT_LT(ds.p90, 2.3);

  // Damage carried into 3D: the red rule on the colours, and the fused probability > 0.5, both
  // find the true damaged area within 30% (10 frames of 960x540; the 1080p benchmark is the
  // measure of accuracy).
  const double truth_area = scene["ground_truth"]["damage_area_mm2"].get<double>();
  ASSERT_GT(truth_area, 100);
  quantify::QuantifyOptions qo;
  const quantify::QuantifyResult red = quantify::Quantify(mesh, qo);
  EXPECT_NEAR(red.damage_area_mm2, truth_area, 0.3 * truth_area);
  for (size_t i = 0; i < mesh.colors.size(); ++i) {
    mesh.colors[i] = mesh.damage[i] > 0.5f ? Rgb8{255, 0, 0} : Rgb8{128, 128, 128};
  }
  const quantify::QuantifyResult fused = quantify::Quantify(mesh, qo);
  std::printf("damage area: truth %.1f mm2, red rule %.1f mm2, fused probability %.1f mm2\n",
              truth_area, red.damage_area_mm2, fused.damage_area_mm2);
  EXPECT_NEAR(fused.damage_area_mm2, truth_area, 0.3 * truth_area);
}

std::string FileBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The same frames give the same model, cameras and mesh, byte for byte, on two threads: a
// re-inspection of one video must not change the JDI.
// The camera-centre error of a run against the truth: RMS after a similarity, and |scale - 1|.
struct CameraError {
  int registered = 0;
  double rms_mm = 0, scale_error = 0;
};

CameraError CameraErrorOf(const ReconstructResult& r, const nlohmann::json& scene) {
  std::vector<Eigen::Vector3d> got, truth;
  for (size_t f = 0; f < r.frames.size(); ++f) {
    if (!r.cam_from_world[f]) continue;
    got.push_back(CameraCenter(*r.cam_from_world[f]));
    truth.push_back(CameraCenter(PoseFromJson(scene["frames"][f]["cam_from_world"])));
  }
  CameraError e;
  e.registered = static_cast<int>(got.size());
  if (got.size() < 3) return e;
  const Similarity3 s = EstimateSimilarity(got, truth);
  double ss = 0;
  for (size_t i = 0; i < got.size(); ++i) ss += (s.Apply(got[i]) - truth[i]).squaredNorm();
  e.rms_mm = std::sqrt(ss / got.size());
  e.scale_error = std::abs(s.scale - 1.0);
  return e;
}

// The synthetic frames as JPEG photos in TempDir(name): frame f's pixels changed by
// `pixels(f, image)` and its EXIF set by `exif(f, tags)` (no EXIF written when it sets none).
fs::path SynthPhotos(const std::string& name, const std::function<void(int, cv::Mat&)>& pixels,
                     const std::function<void(int, Exiv2::ExifData&)>& exif) {
  const fs::path dir = TempDir(name);
  fs::create_directories(dir);
  int n = 0;
  for (const auto& e : fs::directory_iterator(SynthDir() / "images")) (void)e, ++n;
  for (int f = 0; f < n; ++f) {
    cv::Mat image = cv::imread((SynthDir() / "images" / fmt::format("{:04d}.png", f)).string());
    pixels(f, image);
    const fs::path p = dir / fmt::format("{:04d}.jpg", f);
    cv::imwrite(p.string(), image, {cv::IMWRITE_JPEG_QUALITY, 95});
    Exiv2::ExifData tags;
    exif(f, tags);
    if (tags.empty()) continue;
    auto file = Exiv2::ImageFactory::open(p.string());
    file->readMetadata();
    file->setExifData(tags);
    file->writeMetadata();
  }
  return dir;
}

// A phone's photos: the frames as JPEGs with EXIF Orientation `orientation(i)` (0: none) and,
// where `turn_pixels(i)`, their pixels stored turned a quarter counter-clockwise (so that tag 6
// shows them as the others).
fs::path PhonePhotos(const std::string& name, const std::function<int(int)>& orientation,
                     const std::function<bool(int)>& turn_pixels) {
  return SynthPhotos(
      name,
      [&](int f, cv::Mat& image) {
        if (turn_pixels(f)) cv::rotate(image, image, cv::ROTATE_90_COUNTERCLOCKWISE);
      },
      [&](int f, Exiv2::ExifData& tags) {
        if (orientation(f) != 0) {
          tags["Exif.Image.Orientation"] = static_cast<uint16_t>(orientation(f));
        }
      });
}

// Options for a camera-position test on the synthetic frames' markers: no dense surface,
// sequential matching as for a video.
ReconstructOptions SynthPhotoOptions(const fs::path& input, const std::string& name,
                                     const nlohmann::json& scene) {
  ReconstructOptions o;
  o.input = input;
  o.out_dir = TempDir(name + "_out");
  for (const auto& m : scene["markers"]) {
    o.marker_mm_by_id[m["id"].get<int>()] = m["size_mm"].get<double>();
  }
  o.quiet = true;
  o.exhaustive_up_to = 0;
  o.dense = false;
  return o;
}

// Frames held either way up (issue: mixed EXIF orientations) reconstruct as one camera, as
// well as the same frames all held one way: within 10 % of its camera-position RMS and scale
// error (each at least 0.05 mm and 0.1 %, the run-to-run noise of different pixels).
TEST(Reconstruct, FramesHeldEitherWayUpAreOneCamera) {
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(SynthDir() / "scene.json"));
  auto run = [&](const fs::path& input, const std::string& name) {
    ReconstructOptions o = SynthPhotoOptions(input, name, scene);
    o.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");  // for 960x540 pictures
    const ReconstructResult r = RunReconstruct(o);
    EXPECT_EQ(r.orientation.size(), r.frames.size()) << name;
    return std::make_pair(r, CameraErrorOf(r, scene));
  };
  const auto [plain, plain_error] =
      run(PhonePhotos(
              "held_plain", [](int) { return 0; }, [](int) { return false; }),
          "plain");
  ASSERT_GE(plain_error.registered, 9);
  // Held upright (6) for two thirds, sideways (1) for one: the sensor's pixels are stored
  // alike, and used as stored.
  const auto [phone, phone_error] =
      run(PhonePhotos(
              "held_phone", [](int f) { return f % 3 == 0 ? 1 : 6; }, [](int) { return false; }),
          "phone");
  // A third stored turned by software, with the tag that shows them upright.
  const auto [turned, turned_error] =
      run(PhonePhotos(
              "held_turned", [](int f) { return f % 3 == 0 ? 6 : 0; },
              [](int f) { return f % 3 == 0; }),
          "turned");
  // All held upright (6): shown upright, read in place, and the 960x540 intrinsics turned
  // with them.
  const auto [upright, upright_error] =
      run(PhonePhotos(
              "held_upright", [](int) { return 6; }, [](int) { return false; }),
          "upright");
  std::printf(
      "camera RMS / scale error: plain %.3f mm / %.4f %%, phone %.3f mm / %.4f %%, "
      "turned %.3f mm / %.4f %%, upright %.3f mm / %.4f %%\n",
      plain_error.rms_mm, 100 * plain_error.scale_error, phone_error.rms_mm,
      100 * phone_error.scale_error, turned_error.rms_mm, 100 * turned_error.scale_error,
      upright_error.rms_mm, 100 * upright_error.scale_error);
  EXPECT_EQ(upright.FirstCamera().width, 540);
  EXPECT_NEAR(upright.FirstCamera().cx, 539 - plain.FirstCamera().cy, 3.0);
  for (const FrameOrientation& f : upright.orientation) {
    EXPECT_FALSE(f.rewritten);
    EXPECT_EQ(f.turn, (PixelTurn{90, false}));
  }
  for (const auto& [name, r, e] :
       {std::tuple{"phone", &phone, &phone_error}, std::tuple{"turned", &turned, &turned_error},
        std::tuple{"upright", &upright, &upright_error}}) {
    EXPECT_EQ(e->registered, plain_error.registered) << name;
    EXPECT_LE(e->rms_mm, std::max(1.1 * plain_error.rms_mm, plain_error.rms_mm + 0.05)) << name;
    EXPECT_LE(e->scale_error,
              std::max(1.1 * plain_error.scale_error, plain_error.scale_error + 0.001))
        << name;
  }
  // The phone's frames were all written as stored into its frames folder (a reader honouring
  // EXIF would turn two thirds); the turned ones were read in place.
  EXPECT_EQ(phone.FirstCamera().width, 960);
  for (const FrameOrientation& f : phone.orientation) {
    EXPECT_TRUE(f.rewritten);
    EXPECT_TRUE(f.turn.Identity());
  }
  for (const FrameOrientation& f : turned.orientation) EXPECT_FALSE(f.rewritten);
  EXPECT_EQ(turned.FirstCamera().width, 960);
  // cameras.json records each frame's orientation, and reads back.
  const ReconstructResult back =
      ReadReconstructResult(fs::temp_directory_path() / "jointdq_reconstruct_test_phone_out");
  ASSERT_EQ(back.orientation.size(), back.frames.size());
  EXPECT_EQ(back.orientation[1].exif_orientation, 6);
  EXPECT_EQ(back.orientation[0].exif_orientation, 1);
  EXPECT_TRUE(back.orientation[0].turn.Identity());
}

// How the second phone of TwoPhonePhotos sees the slab.
enum class SecondPhone {
  kFinerSensor,  // the same view at 1280x720 (1000 px; 35 mm equivalent 29 mm, as the first)
  kNarrower,     // the centre 80 % at 1280x720 (1250 px: 37 mm), a longer lens or a zoom
};

// Photos from two phones: the frames as JPEGs with EXIF FocalLength and FocalLengthIn35mmFilm
// of the synthetic camera (750 px at 960x540: 29 mm) and, where `second(i)`, as the second
// phone takes them.
fs::path TwoPhonePhotos(const std::string& name, const std::function<bool(int)>& second,
                        SecondPhone phone = SecondPhone::kFinerSensor) {
  const bool narrower = phone == SecondPhone::kNarrower;
  return SynthPhotos(
      name,
      [&](int f, cv::Mat& image) {
        if (!second(f)) return;
        const cv::Mat view = narrower ? image(cv::Rect(96, 54, 768, 432)).clone() : image;
        cv::resize(view, image, cv::Size(1280, 720), 0, 0, cv::INTER_LINEAR);
      },
      [&](int f, Exiv2::ExifData& tags) {
        tags["Exif.Image.Make"] = "Test";
        tags["Exif.Image.Model"] = second(f) ? "Phone B" : "Phone A";
        tags["Exif.Photo.FocalLength"] =
            second(f) ? Exiv2::URational(50, 10) : Exiv2::URational(40, 10);
        tags["Exif.Photo.FocalLengthIn35mmFilm"] =
            static_cast<uint16_t>(second(f) && narrower ? 37 : 29);
      });
}

// A folder mixing two phones (another sensor size and focal length for a third of the frames)
// reconstructs with one set of intrinsics per camera, each refined from its EXIF focal length:
// every frame registered, both focal lengths within 3 %, the cameras within 1.5 mm and the
// scale within 1.5 %. (Against one phone, the second camera's own focal length is one more
// unknown that trades off with distance over a nearly flat slab: on this 10-frame sweep the
// camera-position RMS goes from 0.20 to 0.94 mm and the scale error from 0.48 to 0.86 %;
// docs/reconstruct.md, "Frames from more than one camera".)
TEST(Reconstruct, FramesOfTwoCamerasRegisterWithTheirOwnIntrinsics) {
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(SynthDir() / "scene.json"));
  auto run = [&](const fs::path& input, const std::string& name) {
    const ReconstructResult r = RunReconstruct(SynthPhotoOptions(input, name, scene));
    return std::make_pair(r, CameraErrorOf(r, scene));
  };
  const auto [one, one_error] = run(TwoPhonePhotos("one_phone", [](int) { return false; }), "one");
  ASSERT_GE(one_error.registered, 9);
  ASSERT_EQ(one.cameras.NumCameras(), 1);
  const fs::path two_phones = TwoPhonePhotos("two_phones", [](int f) { return f % 3 == 1; });
  const auto [two, two_error] = run(two_phones, "two");
  std::printf(
      "camera RMS / scale error: one phone %.3f mm / %.4f %%, two phones %.3f mm / %.4f "
      "%%; focal lengths %.1f px, %.1f and %.1f px (true 750, 1000)\n",
      one_error.rms_mm, 100 * one_error.scale_error, two_error.rms_mm, 100 * two_error.scale_error,
      one.FirstCamera().fx, two.cameras.cameras.at(0).fx, two.cameras.cameras.at(1).fx);
  ASSERT_EQ(two.cameras.NumCameras(), 2);
  EXPECT_EQ(two_error.registered, one_error.registered);
  EXPECT_EQ(two.cameras.cameras[1].width, 1280);
  EXPECT_NEAR(two.cameras.cameras[0].fx, 750, 0.03 * 750);
  EXPECT_NEAR(two.cameras.cameras[1].fx, 1000, 0.03 * 1000);
  for (size_t f = 0; f < two.frames.size(); ++f) {
    EXPECT_EQ(two.cameras.camera_of_frame[f], f % 3 == 1 ? 1 : 0) << f;
  }
  EXPECT_NE(two.intrinsics_source.find("camera 2: exif"), std::string::npos)
      << two.intrinsics_source;
  EXPECT_LT(two_error.rms_mm, 1.5);
  EXPECT_LT(two_error.scale_error, 0.015);
  const auto [narrow, narrow_error] =
      run(TwoPhonePhotos(
              "narrow_phone", [](int f) { return f % 3 == 1; }, SecondPhone::kNarrower),
          "narrow");
  std::printf(
      "narrower second phone: %.3f mm / %.4f %%, focal lengths %.1f and %.1f px (true "
      "750, 1250)\n",
      narrow_error.rms_mm, 100 * narrow_error.scale_error, narrow.cameras.cameras.at(0).fx,
      narrow.cameras.cameras.at(1).fx);
  EXPECT_EQ(narrow_error.registered, one_error.registered);
  EXPECT_NEAR(narrow.cameras.cameras[0].fx, 750, 0.03 * 750);
  EXPECT_NEAR(narrow.cameras.cameras[1].fx, 1250, 0.03 * 1250);
  EXPECT_LT(narrow_error.rms_mm, 1.5);
  EXPECT_LT(narrow_error.scale_error, 0.015);
  // Given intrinsics describe one camera: refused for the two phones' folder, by name.
  ReconstructOptions given;
  given.input = two_phones;
  given.out_dir = TempDir("two_given_out");
  given.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");
  given.quiet = true;
  try {
    (void)RunReconstruct(given);
    ADD_FAILURE() << "--intrinsics were applied to two cameras";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the frames come from 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Phone B"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(given.out_dir));
}

// The 3D stage colours only the vertices the band keeps: those get exactly the colours and
// damage of colouring them all, the others stay grey with no damage. The true poses of the
// synthetic frames and points on the slab stand in for the structure from motion.
TEST(Reconstruct, DenseColoursOnlyTheVerticesKept) {
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(SynthDir() / "scene.json"));
  DenseInput in;
  const CameraIntrinsics k = ReadIntrinsicsFile(SynthDir() / "scene.json");
  for (const auto& f : scene["frames"]) {
    in.frames.push_back(SynthDir() / f["image"].get<std::string>());
    in.cam_from_world.emplace_back(PoseFromJson(f["cam_from_world"]));
    in.probability.push_back(SynthDir() / f["mask"].get<std::string>());
  }
  in.cameras = FrameCameras::One(k, static_cast<int>(in.frames.size()));
  for (double x = 0; x <= 500; x += 25) {
    for (double y = -60; y <= 60; y += 20) in.sparse_points.emplace_back(x, y, 0);
  }
  DenseOptions o;
  o.band = 60;
  o.sweep_views = 6;
  o.sweep_image_size = 480;
  const DenseResult all = BuildDenseSurface(in, o);
  ASSERT_GT(all.mesh.num_vertices(), 1000u);
  DenseResult some = BuildDenseGeometry(in, o);
  ASSERT_EQ(some.mesh.positions, all.mesh.positions);
  std::vector<char> keep;
  for (size_t v = 0; v < some.mesh.positions.size(); ++v) keep.push_back(v % 3 != 0 ? 1 : 0);
  ColorDenseSurface(in, o, keep, some);
  EXPECT_EQ(some.color_views, all.color_views);
  int kept = 0, damaged = 0;
  for (size_t v = 0; v < keep.size(); ++v) {
    if (keep[v]) {
      ++kept;
      damaged += all.mesh.damage[v] > 0.5 ? 1 : 0;
      EXPECT_EQ(some.mesh.colors[v].r, all.mesh.colors[v].r) << v;
      EXPECT_EQ(some.mesh.colors[v].g, all.mesh.colors[v].g) << v;
      EXPECT_EQ(some.mesh.colors[v].b, all.mesh.colors[v].b) << v;
      EXPECT_EQ(some.mesh.damage[v], all.mesh.damage[v]) << v;
    } else {
      EXPECT_EQ(some.mesh.colors[v].r, 128) << v;
      EXPECT_EQ(some.mesh.damage[v], 0.f) << v;
    }
  }
  EXPECT_GT(kept, 1000);
  EXPECT_GT(damaged, 100);  // the kept vertices hold some of the true damage
  keep.pop_back();
  EXPECT_THROW(ColorDenseSurface(in, o, keep, some), std::invalid_argument);
}

TEST(Reconstruct, ReRunIsRepeatable) {
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(SynthDir() / "scene.json"));
  ReconstructOptions o;
  o.input = SynthDir() / "images";
  o.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");
  for (const auto& m : scene["markers"]) {
    o.marker_mm_by_id[m["id"].get<int>()] = m["size_mm"].get<double>();
  }
  o.quiet = true;
  o.exhaustive_up_to = 0;
  o.threads = 2;
  o.features.max_image_size = 640;
  o.features.max_features = 1500;
  o.dense_options.sweep_image_size = 480;
  std::vector<fs::path> dirs;
  for (const char* name : {"repeat_a", "repeat_b"}) {
    o.out_dir = TempDir(name);
    RunReconstruct(o);
    dirs.push_back(o.out_dir);
  }
  for (const char* f : {"cameras.json", "sparse.ply", "mesh.ply"}) {
    const std::string a = FileBytes(dirs[0] / f), b = FileBytes(dirs[1] / f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == b) << f << " differs between two runs";
  }
}

TEST(Reconstruct, WithoutScaleSaysWhyAndIsNotMm) {
  ReconstructOptions o;
  o.input = SynthDir() / "images";
  o.out_dir = TempDir("noscale");
  o.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");
  o.quiet = true;
  o.exhaustive_up_to = 0;
  o.features.max_image_size = 640;
  o.features.max_features = 1500;
  o.dense = false;               // the dense stage is covered above; this test is about units
  o.max_camera_height_mm = 100;  // below these cameras: only a metric run may warn of it
  const ReconstructResult r = RunReconstruct(o);
  EXPECT_EQ(r.scale_source, "none");
  EXPECT_FALSE(fs::exists(o.out_dir / "mesh.ply"));
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.back().find("not mm"), std::string::npos);
  for (const std::string& w : r.warnings) EXPECT_EQ(w.find("above the slab"), std::string::npos);
  const nlohmann::json recon = nlohmann::json::parse(std::ifstream(o.out_dir / "recon.json"));
  EXPECT_EQ(recon["units"], "arbitrary");

  // Required (jointdq run): refused once the cameras are solved, with the dense surface asked
  // for but not built, and nothing written.
  o.require_metric = true;
  o.dense = true;
  o.out_dir = TempDir("required");
  EXPECT_THROW(RunReconstruct(o), NoMetricScale);
  EXPECT_FALSE(fs::exists(o.out_dir / "mesh.ply"));
  EXPECT_FALSE(fs::exists(o.out_dir / "recon.json"));
  o.require_metric = false;
  o.dense = false;

  // --assume-length-mm: the observed joint length becomes L, outputs in mm.
  o.assume_length_mm = 500;
  o.out_dir = TempDir("assumed");
  const ReconstructResult a = RunReconstruct(o);
  EXPECT_EQ(a.scale_source, "assumed-length");
  EXPECT_GT(a.mm_per_unit, 0);
  // Metric now, and the cameras (300-500 mm up) are above the 100 mm asked for: a warning that
  // says how high they were and what height to film from.
  bool warned = false;
  for (const std::string& w : a.warnings) {
    if (w.find("above the slab") == std::string::npos) continue;
    warned = true;
    EXPECT_NE(w.find(fmt::format("median {:.0f} mm", a.camera_height_median)), std::string::npos)
        << w;
    EXPECT_NE(w.find("film from 300-500 mm"), std::string::npos) << w;
  }
  EXPECT_TRUE(warned);
  EXPECT_GT(a.camera_height_median, 100);
  const nlohmann::json cams = nlohmann::json::parse(std::ifstream(o.out_dir / "cameras.json"));
  EXPECT_EQ(cams["units"], "mm");
}

TEST(Reconstruct, VideoKeyframesAreWrittenAndRegistered) {
  ReconstructOptions o;
  o.input = SynthDir() / "video.mp4";
  o.out_dir = TempDir("video_out");
  o.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");
  o.video.max_keyframes = 6;
  o.features.max_image_size = 640;
  o.features.max_features = 1500;
  o.quiet = true;
  o.dense = false;
  const ReconstructResult r = RunReconstruct(o);
  EXPECT_EQ(r.frames_in, 6);
  EXPECT_GE(r.frames_registered, 5);
  EXPECT_TRUE(fs::exists(o.out_dir / "frames" / "0005.png"));
  const nlohmann::json cams = nlohmann::json::parse(std::ifstream(o.out_dir / "cameras.json"));
  ASSERT_FALSE(cams["frames"].empty());
  EXPECT_TRUE(fs::exists(cams["frames"][0]["image"].get<std::string>()));
}

std::string ErrorOf(const ReconstructOptions& o) {
  try {
    (void)RunReconstruct(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Reconstruct, BadInputGivesClearErrors) {
  ReconstructOptions o;
  o.quiet = true;
  o.out_dir = TempDir("bad_out");
  o.input = TempDir("missing");
  EXPECT_NE(ErrorOf(o).find("no such video or image folder"), std::string::npos);

  // Too few frames.
  const fs::path few = TempDir("few");
  fs::create_directories(few);
  fs::copy_file(SynthDir() / "images" / "0000.png", few / "0000.png");
  fs::copy_file(SynthDir() / "images" / "0001.png", few / "0001.png");
  o.input = few;
  EXPECT_NE(ErrorOf(o).find("2 frames, at least 3 needed"), std::string::npos) << ErrorOf(o);

  // Textureless frames.
  const fs::path blank = TempDir("blank");
  fs::create_directories(blank);
  for (int i = 0; i < 4; ++i) {
    cv::imwrite((blank / (std::to_string(i) + ".png")).string(),
                cv::Mat(270, 480, CV_8UC3, cv::Scalar(128, 128, 128)));
  }
  o.input = blank;
  EXPECT_NE(ErrorOf(o).find("enough texture"), std::string::npos) << ErrorOf(o);

  // An unreadable video.
  const fs::path video = TempDir("video.mp4");
  std::ofstream(video) << "not a video";
  o.input = video;
  EXPECT_NE(ErrorOf(o).find("cannot open the video"), std::string::npos) << ErrorOf(o);

  // Markers of the wrong size (one size for markers of different sizes).
  o.input = SynthDir() / "images";
  o.intrinsics = ReadIntrinsicsFile(SynthDir() / "scene.json");
  o.marker_mm = 40;
  o.dense = false;
  o.exhaustive_up_to = 0;
  o.features.max_image_size = 640;
  o.features.max_features = 1500;
  const std::string e = ErrorOf(o);
  EXPECT_TRUE(e.find("disagree") != std::string::npos || e.empty()) << e;

  o.marker_mm = -1;
  EXPECT_NE(ErrorOf(o).find("--marker-mm"), std::string::npos);
  o.marker_mm = 0;

  // Colour-masked frames: a missing folder, or one without a picture for every frame, is
  // refused before any work starts, naming the folder and the frame.
  o.dense = true;
  o.colors_dir = TempDir("no_colors");
  EXPECT_NE(ErrorOf(o).find("no such folder of colour-masked"), std::string::npos) << ErrorOf(o);
  fs::create_directories(o.colors_dir);
  fs::copy_file(SynthDir() / "images" / "0000.png", o.colors_dir / "0000.png");
  EXPECT_NE(ErrorOf(o).find("has no colour-masked picture for frame 0001.png"), std::string::npos)
      << ErrorOf(o);
  o.colors_dir.clear();
  o.dense = false;
  o.probability_dir = SynthDir() / "masks";
  EXPECT_NE(ErrorOf(o).find("need the dense surface"), std::string::npos) << ErrorOf(o);
}

}  // namespace
}  // namespace jointdq::reconstruct
