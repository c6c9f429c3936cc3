// Incremental SfM, bundle adjustment, marker scale and slab alignment on synthetic
// correspondences: known points seen through known poses must be recovered up to a similarity.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <optional>
#include <random>

#include "core/error.h"
#include "reconstruct/alignment.h"
#include "reconstruct/bundle_adjustment.h"
#include "reconstruct/colmap_sfm.h"
#include "reconstruct/features.h"
#include "reconstruct/frames.h"
#include "reconstruct/markers.h"
#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {
namespace {

struct SyntheticScene {
  CameraIntrinsics k{960, 540, 750, 750, 479.5, 269.5, 0, 0};
  FrameCameras cameras;  // k for every frame, or every third frame by a second camera
  std::vector<Pose> poses;
  std::vector<Eigen::Vector3d> points;
  std::vector<FrameFeatures> features;
  std::vector<std::vector<int>> point_of_keypoint;  // per frame
  std::vector<PairMatches> pairs;
};

Pose LookDown(const Eigen::Vector3d& center, double yaw, double tilt) {
  const Eigen::Matrix3d r_wc = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                                   .matrix();
  Pose p = Pose::Identity();
  p.linear() = r_wc.transpose();
  p.translation() = -r_wc.transpose() * center;
  return p;
}

// A slab at z = 0 with a groove along x (points down to -30 mm), filmed by a sweep along x;
// with `second`, every third frame (1, 4, 7, ...) by that camera.
SyntheticScene MakeScene(int frames, double noise_px, unsigned seed,
                         const std::optional<CameraIntrinsics>& second = std::nullopt) {
  SyntheticScene s;
  s.cameras = FrameCameras::One(s.k, frames);
  if (second) {
    s.cameras.cameras.push_back(*second);
    for (int f = 1; f < frames; f += 3) s.cameras.camera_of_frame[static_cast<size_t>(f)] = 1;
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-150, 650), uy(-250, 250), u01(0, 1);
  std::normal_distribution<double> noise(0, noise_px);
  for (int i = 0; i < 3000; ++i) {
    const double y = uy(rng);
    const double z = std::abs(y) < 5 ? -30 * u01(rng) : (u01(rng) < 0.1 ? -5 * u01(rng) : 0);
    s.points.emplace_back(ux(rng), y, z);
  }
  for (int f = 0; f < frames; ++f) {
    const double x = -50 + 550.0 * f / (frames - 1);
    s.poses.push_back(LookDown({x, 20 * std::sin(f * 0.7), 500 + 30 * std::cos(f * 0.5)},
                               0.05 * std::sin(f * 1.3), 0.1 * std::sin(f * 0.4)));
  }
  std::vector<std::vector<int>> kp_of_point(frames, std::vector<int>(s.points.size(), -1));
  for (int f = 0; f < frames; ++f) {
    FrameFeatures ff;
    std::vector<int> points_seen;
    const CameraIntrinsics& k = s.cameras.ForFrame(f);
    ff.width = k.width;
    ff.height = k.height;
    for (size_t p = 0; p < s.points.size(); ++p) {
      const Eigen::Vector3d c = s.poses[f] * s.points[p];
      if (c.z() <= 0) continue;
      const Eigen::Vector2d uv = k.Project(c) + Eigen::Vector2d(noise(rng), noise(rng));
      if (uv.x() < 0 || uv.y() < 0 || uv.x() > k.width - 1 || uv.y() > k.height - 1) continue;
      kp_of_point[f][p] = static_cast<int>(ff.keypoints.size());
      ff.keypoints.push_back(uv);
      points_seen.push_back(static_cast<int>(p));
      ff.colors.push_back(Rgb8{128, 128, 128});
    }
    s.features.push_back(ff);
    s.point_of_keypoint.push_back(points_seen);
  }
  for (int i = 0; i < frames; ++i) {
    for (int j = i + 1; j < std::min(frames, i + 5); ++j) {
      PairMatches pm{i, j, {}};
      for (size_t p = 0; p < s.points.size(); ++p) {
        if (kp_of_point[i][p] >= 0 && kp_of_point[j][p] >= 0) {
          pm.matches.emplace_back(kp_of_point[i][p], kp_of_point[j][p]);
        }
      }
      if (pm.matches.size() >= 30) s.pairs.push_back(pm);
    }
  }
  return s;
}

struct PoseErrors {
  double position_rms = 0, max_rotation_deg = 0, scale = 0;
};

// Similarity-aligns the recovered camera centres to the truth and compares.
PoseErrors Compare(const Reconstruction& rec, const std::vector<Pose>& truth) {
  std::vector<Eigen::Vector3d> a, b;
  for (size_t f = 0; f < truth.size(); ++f) {
    if (!rec.cam_from_world[f]) continue;
    a.push_back(CameraCenter(*rec.cam_from_world[f]));
    b.push_back(CameraCenter(truth[f]));
  }
  const Similarity3 s = EstimateSimilarity(a, b);
  PoseErrors e;
  e.scale = s.scale;
  double ss = 0;
  for (size_t f = 0, i = 0; f < truth.size(); ++f) {
    if (!rec.cam_from_world[f]) continue;
    ss += (s.Apply(a[i]) - b[i]).squaredNorm();
    ++i;
    const Pose aligned = s.ApplyToPose(*rec.cam_from_world[f]);
    e.max_rotation_deg =
        std::max(e.max_rotation_deg, RotationDifferenceDeg(aligned.linear(), truth[f].linear()));
  }
  e.position_rms = std::sqrt(ss / a.size());
  return e;
}

TEST(IncrementalSfm, RecoversExactPosesUpToASimilarity) {
  const SyntheticScene s = MakeScene(12, 0.0, 1);
  SfmOptions o;
  o.refine_focal = false;
  o.refine_distortion = false;
  SfmStats stats;
  const Reconstruction rec = IncrementalSfm(s.features, s.pairs, s.cameras, o, &stats);
  EXPECT_EQ(rec.NumRegistered(), 12);
  EXPECT_GT(rec.NumPoints(), 1000);
  EXPECT_LT(rec.MeanReprojectionError(), 1e-3);
  const PoseErrors e = Compare(rec, s.poses);
  EXPECT_LT(e.position_rms, 1e-3);  // mm, cameras ~500 mm away
  EXPECT_LT(e.max_rotation_deg, 1e-3);
}

TEST(IncrementalSfm, NoisyObservationsWithWrongFocalAreRefined) {
  const SyntheticScene s = MakeScene(14, 0.5, 2);
  FrameCameras guess = s.cameras;
  guess.cameras[0].fx = guess.cameras[0].fy = 800;  // 6.7% too long
  SfmOptions o;
  SfmStats stats;
  const Reconstruction rec = IncrementalSfm(s.features, s.pairs, guess, o, &stats);
  EXPECT_EQ(rec.NumRegistered(), 14);
  EXPECT_LT(rec.MeanReprojectionError(), 0.8);
  EXPECT_NEAR(rec.cameras.cameras[0].fx, 750, 10);
  const PoseErrors e = Compare(rec, s.poses);
  EXPECT_LT(e.position_rms, 1.0);
  EXPECT_LT(e.max_rotation_deg, 0.3);
}

// A third of the frames by another phone (another sensor size and focal length): one set of
// intrinsics per camera, both refined from wrong starts, the poses as good as with one camera.
TEST(IncrementalSfm, FramesOfTwoCamerasEachKeepTheirOwnIntrinsics) {
  const CameraIntrinsics other{1280, 720, 1100, 1100, 639.5, 359.5, 0, 0};
  const SyntheticScene s = MakeScene(15, 0.5, 2, other);
  ASSERT_EQ(s.cameras.NumCameras(), 2);
  FrameCameras guess = s.cameras;
  guess.cameras[0].fx = guess.cameras[0].fy = 800;   // 6.7% too long
  guess.cameras[1].fx = guess.cameras[1].fy = 1030;  // 6.4% too short
  SfmOptions o;
  SfmStats stats;
  const Reconstruction rec = IncrementalSfm(s.features, s.pairs, guess, o, &stats);
  EXPECT_EQ(rec.NumRegistered(), 15);
  ASSERT_EQ(rec.cameras.NumCameras(), 2);
  EXPECT_EQ(rec.cameras.camera_of_frame, s.cameras.camera_of_frame);
  EXPECT_LT(rec.MeanReprojectionError(), 0.8);
  EXPECT_NEAR(rec.cameras.cameras[0].fx, 750, 10);
  EXPECT_NEAR(rec.cameras.cameras[1].fx, 1100, 15);
  EXPECT_EQ(rec.cameras.cameras[1].width, 1280);
  const PoseErrors e = Compare(rec, s.poses);
  EXPECT_LT(e.position_rms, 1.0);
  EXPECT_LT(e.max_rotation_deg, 0.3);
}

// Pairs across the two cameras are verified with both cameras' intrinsics: the same matches
// survive as when every frame is taken by one camera.
TEST(MatchFrames, VerifiesPairsAcrossTwoCameras) {
  const CameraIntrinsics other{1280, 720, 1100, 1100, 639.5, 359.5, -0.05, 0.01};
  const SyntheticScene s = MakeScene(9, 0.3, 5, other);
  // Descriptors that name each keypoint's point, so that ratio matching finds exactly the true
  // correspondences.
  std::vector<FrameFeatures> features = s.features;
  for (size_t f = 0; f < features.size(); ++f) {
    FrameFeatures& ff = features[f];
    ff.working_scale = 1;
    ff.descriptors = cv::Mat::zeros(static_cast<int>(ff.keypoints.size()), 128, CV_32F);
    for (int kp = 0; kp < ff.descriptors.rows; ++kp) {
      std::mt19937 rng(static_cast<unsigned>(s.point_of_keypoint[f][static_cast<size_t>(kp)]));
      std::normal_distribution<float> n(0, 1);
      for (int d = 0; d < 128; ++d) ff.descriptors.at<float>(kp, d) = n(rng);
      cv::normalize(ff.descriptors.row(kp), ff.descriptors.row(kp));
    }
  }
  MatchOptions mo;
  mo.window = 3;
  const std::vector<PairMatches> pairs = MatchFrames(features, s.cameras, mo, 2);
  // The share of each pair's true matches that pass the essential-matrix check, by whether the
  // pair's frames share a camera (RANSAC at 1 px drops a few true matches of any pair).
  double kept[2] = {0, 0};
  int count[2] = {0, 0};
  for (const PairMatches& p : pairs) {
    const auto truth = std::find_if(s.pairs.begin(), s.pairs.end(),
                                    [&](const PairMatches& t) { return t.i == p.i && t.j == p.j; });
    ASSERT_NE(truth, s.pairs.end());
    const double share = static_cast<double>(p.matches.size()) / truth->matches.size();
    const int across = s.cameras.Shared(p.i, p.j) ? 0 : 1;
    kept[across] += share;
    ++count[across];
    EXPECT_GT(share, 0.75) << p.i << "-" << p.j;
  }
  ASSERT_GE(count[0], 6);
  ASSERT_GE(count[1], 8);
  EXPECT_GT(kept[1] / count[1], 0.97 * kept[0] / count[0]);
}

TEST(IncrementalSfm, RefusesFramesThatDoNotOverlap) {
  SyntheticScene s = MakeScene(6, 0.0, 3);
  s.pairs.clear();
  SfmOptions o;
  EXPECT_THROW((void)IncrementalSfm(s.features, s.pairs, s.cameras, o, nullptr), InputError);
}

// A sweep that looks at the groove (y = 0) from one side, far from the vertical, is told apart
// from sweeps along it, tilted ones and weaving ones.
TEST(SweepSide, OneSidedSweepsAreToldApart) {
  auto sweep = [](auto y_of) {
    std::vector<Eigen::Vector3d> c;
    for (int k = 0; k < 40; ++k) c.emplace_back(12.5 * k, y_of(k), 600);
    return c;
  };
  const SweepSide beside = MeasureSweepSide(sweep([](int) { return 250.0; }));
  EXPECT_NEAR(beside.median_across_deg, std::atan2(250, 600) * 180 / M_PI, 1e-9);  // 22.6
  EXPECT_EQ(beside.one_side_share, 1.0);
  EXPECT_TRUE(beside.OneSided(20));
  EXPECT_FALSE(beside.OneSided(25));
  // Along the joint, a little to one side (the validation sweeps: 2-15 degrees).
  EXPECT_FALSE(MeasureSweepSide(sweep([](int) { return -150.0; })).OneSided(20));
  // Weaving across it, as far out: half the views from each side.
  const SweepSide weave = MeasureSweepSide(sweep([](int k) { return k % 2 ? 250.0 : -250.0; }));
  EXPECT_EQ(weave.one_side_share, 0.5);
  EXPECT_FALSE(weave.OneSided(20));
  // Cameras below the slab are left out; none at all give zeros.
  EXPECT_EQ(MeasureSweepSide({Eigen::Vector3d(0, 300, -10)}).median_across_deg, 0);
}

TEST(SlabAlignment, PutsTheSlabAtZeroAndXAlongThePath) {
  const SyntheticScene s = MakeScene(12, 0.0, 4);
  SfmOptions o;
  o.refine_focal = o.refine_distortion = false;
  Reconstruction rec = IncrementalSfm(s.features, s.pairs, s.cameras, o, nullptr);
  // Scale to mm with the truth, then align.
  const PoseErrors e = Compare(rec, s.poses);
  rec.Transform(Similarity3{e.scale, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
  const SlabAlignment a = AlignToSlab(rec, AlignmentOptions{});
  rec.Transform(a.world_from_model);
  int on_slab = 0, total = 0;
  for (const Track& t : rec.tracks) {
    if (!t.triangulated) continue;
    ++total;
    on_slab += std::abs(t.xyz.z()) < 0.05;
  }
  EXPECT_GT(on_slab, total * 0.8);
  for (size_t f = 0; f < s.poses.size(); ++f) {
    const Pose& p = *rec.cam_from_world[f];
    EXPECT_GT(CameraCenter(p).z(), 400);  // cameras above the slab
    EXPECT_NEAR(CameraCenter(p).z(), CameraCenter(s.poses[f]).z(), 0.05);
  }
  const Eigen::Vector3d path =
      CameraCenter(*rec.cam_from_world.back()) - CameraCenter(*rec.cam_from_world.front());
  EXPECT_GT(path.normalized().x(), 0.99);  // x along the sweep
  EXPECT_NEAR(a.world_from_model.rotation.determinant(), 1.0, 1e-9);
}

TriangulatedMarker Square(int id, double side) {
  TriangulatedMarker m;
  m.id = id;
  m.views = 3;
  m.corners = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(side, 0, 0),
               Eigen::Vector3d(side, side, 0), Eigen::Vector3d(0, side, 0)};
  return m;
}

TEST(MarkerScale, ScalesKnownSquaresAndRefusesDisagreeingSizes) {
  const MarkerScale s = ScaleFromMarkers({Square(1, 2.0), Square(2, 2.02)}, 40, {});
  EXPECT_NEAR(s.mm_per_unit, (20 + 40 / 2.02) / 2, 1e-9);
  EXPECT_EQ(s.markers_used, 2);
  EXPECT_GT(s.relative_uncertainty, 0);
  // Per-id sizes override the default.
  EXPECT_NEAR(ScaleFromMarkers({Square(1, 2.0), Square(2, 3.0)}, 40, {{2, 60.0}}).mm_per_unit, 20,
              1e-9);
  // One size given for markers of different sizes: refused, never a silently wrong scale.
  EXPECT_THROW((void)ScaleFromMarkers({Square(1, 2.0), Square(2, 3.0)}, 40, {}), InputError);
  EXPECT_THROW((void)ScaleFromMarkers({}, 40, {}), InputError);
  // The message names the marker farthest from the others, and the option that sized it.
  const auto message = [](const std::map<int, double>& sizes) {
    try {
      (void)ScaleFromMarkers({Square(1, 2.0), Square(2, 2.0), Square(7, 3.0)}, 40, sizes);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}).find("marker 7 the most: are they all of the size given by --marker-mm"),
            std::string::npos)
      << message({});
  EXPECT_NE(message({{1, 40}, {2, 40}, {7, 40}})
                .find("marker 7 the most: is marker 7's printed size (--marker-size 7:MM) right"),
            std::string::npos)
      << message({{1, 40}, {2, 40}, {7, 40}});
}

TEST(StepOptions, EachStepRefusesValuesItCannotWorkWith) {
  // Defaults pass.
  EXPECT_NO_THROW(FeatureOptions{}.Check());
  EXPECT_NO_THROW(MatchOptions{}.Check());
  EXPECT_NO_THROW(VideoKeyframeOptions{}.Check());
  EXPECT_NO_THROW(SfmOptions{}.Check());
  EXPECT_NO_THROW(BundleOptions{}.Check());
  EXPECT_NO_THROW(ColmapOptions{}.Check());
  EXPECT_NO_THROW(AlignmentOptions{}.Check());
  FeatureOptions features;
  features.max_features = 10;
  EXPECT_THROW(features.Check(), InputError);
  MatchOptions matching;
  matching.ratio = 1.5;
  EXPECT_THROW(matching.Check(), InputError);
  matching = MatchOptions{};
  matching.flann_checks = 0;
  EXPECT_THROW(matching.Check(), InputError);
  VideoKeyframeOptions video;
  video.max_keyframes = 1;
  EXPECT_THROW(video.Check(), InputError);
  SfmOptions sfm;
  sfm.pnp_ransac_px = 0;
  EXPECT_THROW(sfm.Check(), InputError);
  BundleOptions bundle;
  bundle.max_iterations = 0;
  EXPECT_THROW(bundle.Check(), InputError);
  ColmapOptions colmap;
  colmap.executable.clear();
  EXPECT_THROW(colmap.Check(), InputError);
  AlignmentOptions alignment;
  alignment.plane_threshold = -1;
  EXPECT_THROW(alignment.Check(), InputError);
}

}  // namespace
}  // namespace jointdq::reconstruct
