#include "reconstruct/plan_fusion.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/error.h"
#include "testing/analytic_meshes.h"

namespace jointdq::reconstruct {
namespace {

namespace fs = std::filesystem;

// A 30 x 20 mm red spall in a grey slab at height `slab_z`, seen from (cx, 0, 400) mm looking
// straight down through a 400 x 300 px pinhole.
constexpr double kX0 = 10, kX1 = 40, kY0 = -10, kY1 = 10;

CameraIntrinsics Camera() {
  CameraIntrinsics k;
  k.width = 400;
  k.height = 300;
  k.fx = k.fy = 300;
  k.cx = 199.5;
  k.cy = 149.5;
  return k;
}

Pose LookingDown(double cx) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  p.translation() = -(p.linear() * Eigen::Vector3d(cx, 0, 400));
  return p;
}

// Writes the frame the camera sees (each pixel's ray meets the slab at z = slab_z) and its
// probability map; returns the view.
PlanView Render(const fs::path& dir, const std::string& name, const CameraIntrinsics& k, double cx,
                double slab_z) {
  const Pose pose = LookingDown(cx);
  const Eigen::Vector3d center = CameraCenter(pose);
  cv::Mat bgr(k.height, k.width, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat prob(k.height, k.width, CV_8U, cv::Scalar(0));
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector2d n = k.Unproject({u, v});
      const Eigen::Vector3d dir_world =
          pose.linear().transpose() * Eigen::Vector3d(n.x(), n.y(), 1);
      const double s = (slab_z - center.z()) / dir_world.z();
      const Eigen::Vector3d p = center + s * dir_world;
      if (p.x() >= kX0 && p.x() <= kX1 && p.y() >= kY0 && p.y() <= kY1) {
        bgr.at<cv::Vec3b>(v, u) = cv::Vec3b(0, 0, 255);
        prob.at<std::uint8_t>(v, u) = 255;
      }
    }
  }
  PlanView view;
  view.camera = &k;
  view.cam_from_world = pose;
  view.colors = dir / (name + ".png");
  view.probability = dir / (name + "_p.png");
  cv::imwrite(view.colors.string(), bgr);
  cv::imwrite(view.probability.string(), prob);
  return view;
}

class PlanFusion : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointdq_plan_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The slab mesh at height z: 120 x 80 mm about the origin at 1 mm.
  static ColoredMesh Slab(double z) {
    ColoredMesh m = testing::MakeGrid(120, 80, 1.0, {-60, -40},
                                      [](double, double) { return testing::kConcreteGrey; });
    for (auto& p : m.positions) p.z() = z;
    return m;
  }

  fs::path dir_;
  CameraIntrinsics k_ = Camera();
};

// Red cells' area and whether the cell at (x, y) is red.
double RedArea(const PlanMap& plan) {
  double area = 0;
  for (size_t c = 0; c < plan.colors.size(); ++c) {
    if (plan.seen[c] && plan.colors[c] == Rgb8{255, 0, 0}) area += plan.cell_mm * plan.cell_mm;
  }
  return area;
}
bool RedAt(const PlanMap& plan, double x, double y) {
  const long c = plan.CellAt(x, y);
  return c >= 0 && plan.colors[static_cast<size_t>(c)] == Rgb8{255, 0, 0};
}

TEST_F(PlanFusion, ViewsAgreeOnTheOutlineOnTheSlabPlane) {
  // A raised slab seen obliquely: the outline lands where it is only when the plan's points
  // lie at the slab's height (at z = 0 it would fall 2.5 mm off along x).
  std::vector<PlanView> views = {Render(dir_, "a", k_, 25, 5), Render(dir_, "b", k_, 0, 5),
                                 Render(dir_, "c", k_, 200, 5)};
  PlanFusionOptions o;
  o.cell_mm = 0.5;
  const PlanMap plan = FusePlanMap(views, Slab(5), o);
  EXPECT_NEAR(plan.x0_mm, -60, 1e-9);
  EXPECT_EQ(plan.width, 241);
  EXPECT_EQ(plan.height, 161);
  EXPECT_NEAR(RedArea(plan), 600, 40);  // the 30 x 20 mm spall, to about a pixel's blur
  EXPECT_TRUE(RedAt(plan, kX0 + 1, 0));
  EXPECT_TRUE(RedAt(plan, kX1 - 1, 9));
  EXPECT_FALSE(RedAt(plan, kX0 - 1.5, 0));
  EXPECT_FALSE(RedAt(plan, kX1 + 1.5, 0));
  ASSERT_EQ(plan.damage.size(), plan.colors.size());
  EXPECT_GT(plan.damage[static_cast<size_t>(plan.CellAt(25, 0))], 0.99f);
  EXPECT_LT(plan.damage[static_cast<size_t>(plan.CellAt(-25, 0))], 0.01f);
  // The oblique view alone: at z = 0 its cell 1.5 mm before the spall would see 0.7 mm into it.
  const PlanMap oblique = FusePlanMap({views[2]}, Slab(5), o);
  EXPECT_TRUE(RedAt(oblique, kX0 + 1, 0));
  EXPECT_FALSE(RedAt(oblique, kX0 - 1.5, 0));
  EXPECT_FALSE(RedAt(oblique, kX1 + 1.5, 0));
  EXPECT_NEAR(RedArea(oblique), 600, 40);
}

TEST_F(PlanFusion, CellsNoViewSeesAreMarkedUnseen) {
  std::vector<PlanView> views = {Render(dir_, "a", k_, 0, 0)};
  views[0].probability.clear();
  ColoredMesh wide = Slab(0);
  wide.positions.push_back({900, 0, 0});  // stretches the extent far out of the picture
  wide.colors.push_back(testing::kConcreteGrey);
  const PlanMap plan = FusePlanMap(views, wide, PlanFusionOptions{});
  EXPECT_TRUE(plan.damage.empty());
  EXPECT_GE(plan.CellAt(25, 0), 0);
  EXPECT_EQ(plan.CellAt(800, 0), -1);
  EXPECT_EQ(plan.CellAt(-1000, 0), -1);
}

TEST_F(PlanFusion, BadInputIsRefusedNamingTheFile) {
  std::vector<PlanView> views = {Render(dir_, "a", k_, 0, 0)};
  EXPECT_THROW((void)FusePlanMap({}, Slab(0), PlanFusionOptions{}), InputError);
  EXPECT_THROW((void)FusePlanMap(views, ColoredMesh{}, PlanFusionOptions{}), InputError);
  PlanFusionOptions bad;
  bad.cell_mm = 0;
  EXPECT_THROW((void)FusePlanMap(views, Slab(0), bad), InputError);
  bad.cell_mm = 1e-4;  // far too many cells
  EXPECT_THROW((void)FusePlanMap(views, Slab(0), bad), InputError);

  std::vector<PlanView> missing = views;
  missing[0].colors = dir_ / "none.png";
  try {
    (void)FusePlanMap(missing, Slab(0), PlanFusionOptions{});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("none.png"), std::string::npos) << e.what();
  }
  cv::imwrite((dir_ / "small.png").string(), cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0)));
  std::vector<PlanView> small = views;
  small[0].colors = dir_ / "small.png";
  EXPECT_THROW((void)FusePlanMap(small, Slab(0), PlanFusionOptions{}), InputError);
  std::vector<PlanView> small_p = views;
  small_p[0].probability = dir_ / "small.png";
  EXPECT_THROW((void)FusePlanMap(small_p, Slab(0), PlanFusionOptions{}), InputError);
}

}  // namespace
}  // namespace jointdq::reconstruct
