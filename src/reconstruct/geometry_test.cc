// Invariants of the multi-view geometry on synthetic data.
#include "reconstruct/geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <random>

#include "reconstruct/camera_model.h"
#include "reconstruct/dense.h"

namespace jointdq::reconstruct {
namespace {

Pose LookDown(const Eigen::Vector3d& center, double yaw) {
  // Camera above the slab looking down: camera z = -world z.
  Eigen::Matrix3d r_wc;  // world_from_cam rotation: columns are the camera axes in world
  const Eigen::Vector3d x(std::cos(yaw), std::sin(yaw), 0);
  const Eigen::Vector3d z(0, 0, -1);
  r_wc.col(0) = x;
  r_wc.col(1) = z.cross(x);
  r_wc.col(2) = z;
  Pose p = Pose::Identity();
  p.linear() = r_wc.transpose();
  p.translation() = -r_wc.transpose() * center;
  return p;
}

TEST(Geometry, TriangulationOfExactProjectionsIsExact) {
  const std::vector<Pose> poses = {LookDown({0, 0, 500}, 0), LookDown({100, 20, 520}, 0.1),
                                   LookDown({200, -10, 480}, -0.1)};
  const Eigen::Vector3d x(60, 30, -4);
  std::vector<Eigen::Vector2d> obs;
  for (const Pose& p : poses) {
    const Eigen::Vector3d c = p * x;
    obs.emplace_back(c.x() / c.z(), c.y() / c.z());
  }
  EXPECT_LT((TriangulateDlt(poses, obs) - x).norm(), 1e-9);
  EXPECT_GT(MaxTriangulationAngle({CameraCenter(poses[0]), CameraCenter(poses[2])}, x), 0.3);
}

TEST(Geometry, SimilarityRecoveredAndPosesStayConsistent) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-100, 100);
  Similarity3 truth;
  truth.scale = 2.5;
  truth.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  truth.translation = Eigen::Vector3d(10, -20, 30);
  std::vector<Eigen::Vector3d> a, b;
  for (int i = 0; i < 20; ++i) {
    a.emplace_back(u(rng), u(rng), u(rng));
    b.push_back(truth.Apply(a.back()));
  }
  const Similarity3 s = EstimateSimilarity(a, b);
  EXPECT_NEAR(s.scale, 2.5, 1e-9);
  EXPECT_LT(RotationDifferenceDeg(s.rotation, truth.rotation), 1e-6);
  EXPECT_LT((s.translation - truth.translation).norm(), 1e-8);
  // A transformed pose sees the transformed point at the same pixel.
  const Pose cam = LookDown({0, 0, 500}, 0.2);
  const Pose moved = truth.ApplyToPose(cam);
  const Eigen::Vector3d p = cam * a[0], q = moved * truth.Apply(a[0]);
  EXPECT_NEAR(p.x() / p.z(), q.x() / q.z(), 1e-12);
  EXPECT_NEAR(p.y() / p.z(), q.y() / q.z(), 1e-12);
  EXPECT_LT((CameraCenter(moved) - truth.Apply(CameraCenter(cam))).norm(), 1e-9);
  // Compose applies the right-hand transform first.
  const Similarity3 c = truth.Compose(s);
  EXPECT_LT((c.Apply(a[1]) - truth.Apply(s.Apply(a[1]))).norm(), 1e-9);
}

}  // namespace
}  // namespace jointdq::reconstruct

TEST(Dense, FillsEnclosedHolesButNotTheGrooveOrLargeHoles) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat h(40, 60, CV_32F, cv::Scalar(1.0f));
  // A 3 x 3 hole in a slab at height 1: filled with 1.
  for (int y = 5; y < 8; ++y)
    for (int x = 5; x < 8; ++x) h.at<float>(y, x) = nan;
  // A 12 x 12 hole: larger than the limit, kept.
  for (int y = 20; y < 32; ++y)
    for (int x = 5; x < 17; ++x) h.at<float>(y, x) = nan;
  // A hole on a slope (z = x): filled from its rim with heights in between.
  for (int y = 0; y < 40; ++y)
    for (int x = 40; x < 60; ++x) h.at<float>(y, x) = static_cast<float>(x);
  for (int y = 30; y < 34; ++y)
    for (int x = 48; x < 52; ++x) h.at<float>(y, x) = nan;
  // A groove across the whole grid (touches both edges), kept.
  for (int x = 0; x < 60; ++x) h.at<float>(14, x) = nan;
  EXPECT_EQ(jointdq::reconstruct::FillEnclosedHoles(h, 100), 9 + 16);
  for (int y = 5; y < 8; ++y)
    for (int x = 5; x < 8; ++x) EXPECT_FLOAT_EQ(h.at<float>(y, x), 1.0f);
  EXPECT_TRUE(std::isnan(h.at<float>(25, 10)));
  for (int x = 0; x < 60; ++x) EXPECT_TRUE(std::isnan(h.at<float>(14, x)));
  for (int y = 30; y < 34; ++y) {
    for (int x = 48; x < 52; ++x) {
      EXPECT_GE(h.at<float>(y, x), 47.0f);
      EXPECT_LE(h.at<float>(y, x), 52.0f);
    }
  }
  EXPECT_EQ(jointdq::reconstruct::FillEnclosedHoles(h, 0), 0);
}

TEST(Dense, SmoothingTakesOutNoiseAndKeepsASpallWall) {
  // A slab at 0 with +-0.2 noise and a 10-deep spall (x >= 30); NaN cells stay NaN.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> noise(-0.2f, 0.2f);
  cv::Mat h(40, 60, CV_32F);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 60; ++x) h.at<float>(y, x) = (x >= 30 ? -10.0f : 0.0f) + noise(rng);
  h.at<float>(20, 10) = std::numeric_limits<float>::quiet_NaN();
  auto rms = [&](const cv::Mat& m) {
    double ss = 0;
    int n = 0;
    for (int y = 5; y < 35; ++y)
      for (int x = 5; x < 25; ++x)
        if (!std::isnan(m.at<float>(y, x))) ss += m.at<float>(y, x) * m.at<float>(y, x), ++n;
    return std::sqrt(ss / n);
  };
  const double before = rms(h);
  jointdq::reconstruct::SmoothHeights(h, 1.5, 2.0, 2);
  EXPECT_LT(rms(h), before / 2.5);
  EXPECT_TRUE(std::isnan(h.at<float>(20, 10)));
  for (int y = 0; y < 40; ++y) {
    EXPECT_GT(h.at<float>(y, 29), -0.3f);  // the wall is not smeared into the slab
    EXPECT_LT(h.at<float>(y, 30), -9.7f);
  }
}

TEST(Dense, NearNadirViewsOutvoteFarObliqueOnes) {
  using jointdq::reconstruct::ViewResolutionWeight;
  using jointdq::reconstruct::WeightedMedian;
  const Eigen::Vector3d p(10, 0, 0);
  // Straight above at 300 and 600: a quarter of the pixels per mm^2 at twice the distance.
  const double near = ViewResolutionWeight(Eigen::Vector3d(10, 0, 300), p);
  const double far = ViewResolutionWeight(Eigen::Vector3d(10, 0, 600), p);
  EXPECT_NEAR(near / far, 4.0, 1e-9);
  // 45 degrees off at the same height: cos / d^2 = (1 / sqrt 2) / 2.
  const double oblique = ViewResolutionWeight(Eigen::Vector3d(310, 0, 300), p);
  EXPECT_NEAR(oblique / near, 1.0 / (2.0 * std::sqrt(2.0)), 1e-9);
  EXPECT_EQ(ViewResolutionWeight(Eigen::Vector3d(10, 0, -5), p), 0.0);  // below the surface
  EXPECT_EQ(ViewResolutionWeight(p, p), 0.0);

  // One near view sees the spall's red, three far ones miss it: the plain median says grey,
  // the weighted one red. Equal weights give the upper median.
  std::vector<std::pair<std::uint8_t, double>> red{{255, near}, {128, far}, {128, far}, {128, far}};
  EXPECT_EQ(WeightedMedian(red), 255);
  std::vector<std::pair<std::uint8_t, double>> equal{{255, 1}, {128, 1}, {128, 1}, {128, 1}};
  EXPECT_EQ(WeightedMedian(equal), 128);
  std::vector<std::pair<std::uint8_t, double>> two{{10, 1}, {20, 1}};
  EXPECT_EQ(WeightedMedian(two), 20);
  std::vector<std::pair<std::uint8_t, double>> none;
  EXPECT_THROW((void)WeightedMedian(none), std::invalid_argument);
}
