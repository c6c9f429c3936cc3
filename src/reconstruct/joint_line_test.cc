// DetectJointLine on height fields with a known sawcut groove: reconstructed floor, a groove
// that the sweep did not reconstruct at all (missing cells), a heavily spalled joint, and
// raveled rims.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "reconstruct/joint_line.h"

namespace jointdq::reconstruct {
namespace {

constexpr double kCell = 0.36;  // mm, as on the validation joints
constexpr float kMissing = std::numeric_limits<float>::quiet_NaN();

// A 180 x 100 mm slab (z ~ 0, 0.2 mm noise) with a groove of `width_mm` along
// y = slope * x + offset; `floor` is the groove's height (NaN: not reconstructed).
DenseResult Slab(double slope, double offset, double width_mm, float floor, unsigned seed = 1) {
  DenseResult d;
  d.cell = kCell;
  d.grid_width = static_cast<int>(180 / kCell);
  d.grid_height = static_cast<int>(100 / kCell);
  d.x0 = -90;
  d.y0 = -50;
  d.height.create(d.grid_height, d.grid_width, CV_32F);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 0.2f);
  for (int j = 0; j < d.grid_height; ++j) {
    for (int i = 0; i < d.grid_width; ++i) {
      const double x = d.x0 + i * kCell, y = d.y0 + j * kCell;
      const bool in_groove = std::abs(y - (slope * x + offset)) < 0.5 * width_mm;
      d.height.at<float>(j, i) = in_groove ? floor : noise(rng);
    }
  }
  return d;
}

// Sets every cell inside the ellipse (centre cx, cy; half axes ax, ay; mm) to `z`.
void Carve(DenseResult& d, double cx, double cy, double ax, double ay, float z) {
  for (int j = 0; j < d.grid_height; ++j) {
    for (int i = 0; i < d.grid_width; ++i) {
      const double x = d.x0 + i * kCell, y = d.y0 + j * kCell;
      const double u = (x - cx) / ax, v = (y - cy) / ay;
      if (u * u + v * v <= 1) d.height.at<float>(j, i) = z;
    }
  }
}

TEST(JointLine, FindsAReconstructedGroove) {
  const DenseResult d = Slab(0.03, 4.0, 5.0, -12.f);
  const JointLine line = DetectJointLine(d, 3.0, 12.0);
  ASSERT_TRUE(line.found);
  EXPECT_NEAR(line.slope, 0.03, 0.003);
  EXPECT_NEAR(line.offset, 4.0, 0.3);
  EXPECT_NEAR(line.width, 5.0, 2 * kCell);
}

TEST(JointLine, IsFoundInTheGrooveHeightMapWhenThereIsOne) {
  // The matching window's map shows the groove 9 mm wide; the groove window's map 5 mm.
  DenseResult d = Slab(0.0, 0.0, 9.0, -12.f);
  d.groove_height = Slab(0.0, 0.0, 5.0, -12.f).height;
  const JointLine line = DetectJointLine(d, 3.0, 12.0);
  ASSERT_TRUE(line.found);
  EXPECT_NEAR(line.width, 5.0, 2 * kCell);
  d.groove_height.release();
  EXPECT_NEAR(DetectJointLine(d, 3.0, 12.0).width, 9.0, 2 * kCell);
}

TEST(JointLine, FalseHeightsInsideTheGrooveDoNotNarrowIt) {
  // A deep groove whose inside the sweep got partly wrong, as on a 46 mm deep sawcut: in every
  // column one or two cells at a random place across it are at slab level or above it.
  DenseResult d = Slab(0.0, 0.0, 9.0, -40.f);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> across(-4.0, 3.0);
  for (int i = 0; i < d.grid_width; ++i) {
    const int j = static_cast<int>(std::lround((across(rng) - d.y0) / kCell));
    d.height.at<float>(j, i) = 0.1f;
    d.height.at<float>(j + 1, i) = (i % 2) ? 6.5f : -0.2f;
  }
  const JointLine line = DetectJointLine(d, 3.0, 12.0);
  ASSERT_TRUE(line.found);
  EXPECT_NEAR(line.offset, 0.0, 2 * kCell);
  EXPECT_NEAR(line.width, 9.0, 2 * kCell);
}

TEST(JointLine, FindsAGrooveThatWasNotReconstructed) {
  // The sweep saw neither the floor nor the walls: the groove is a band of missing cells.
  const DenseResult d = Slab(-0.02, -6.0, 4.5, kMissing);
  const JointLine line = DetectJointLine(d, 3.0, 12.0);
  ASSERT_TRUE(line.found);
  EXPECT_NEAR(line.slope, -0.02, 0.003);
  EXPECT_NEAR(line.offset, -6.0, 0.3);
  EXPECT_NEAR(line.width, 4.5, 2 * kCell);
}

TEST(JointLine, FindsTheGrooveOfAHeavilySpalledJoint) {
  // Unreconstructed groove; spalls 6 mm deep and wider than a sawcut cover 60 % of the joint
  // on alternate sides, and holes (bright aggregate) lie scattered over the slab.
  DenseResult d = Slab(0.01, 2.0, 6.0, kMissing, 7);
  Carve(d, -60, 2.0 + 12, 25, 14, -6.f);
  Carve(d, -5, 2.0 - 15, 20, 16, -6.f);
  Carve(d, 50, 2.0 + 10, 22, 12, -4.f);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-85, 85), uy(-45, 45);
  for (int k = 0; k < 40; ++k) Carve(d, ux(rng), uy(rng), 1.5, 1.5, kMissing);
  const JointLine line = DetectJointLine(d, 3.0, 12.0);
  ASSERT_TRUE(line.found);
  EXPECT_NEAR(line.slope, 0.01, 0.005);
  EXPECT_NEAR(line.offset + line.slope * 0, 2.0, 0.5);
  EXPECT_NEAR(line.width, 6.0, 3 * kCell);
}

TEST(JointLine, RaveledRimsDoNotWidenTheGroove) {
  // Raveling 2.5 mm deep along the +y rim on 70 % of the joint, in 10 mm patches 0.5 to 2.5 mm
  // wide: the share of all the columns more than 1.5 mm down stays above one half past that
  // wall, and their cross-section alone gave 6.84 mm (centre +0.42). Over the columns whose
  // slab beyond that crossing is sound the groove ends nearer its wall: 6.48 mm (+0.24).
  DenseResult d = Slab(0.0, 0.0, 6.0, -12.f, 4);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int patch = 0; patch < 18; ++patch) {
    if (unit(rng) > 0.7) continue;
    const double width = 0.5 + 2.0 * unit(rng);
    for (int i = 0; i < d.grid_width; ++i) {
      if (static_cast<int>((i * kCell) / 10) != patch) continue;
      for (int j = 0; j < d.grid_height; ++j) {
        const double y = d.y0 + j * kCell;
        if (y >= 3.0 && y < 3.0 + width) d.height.at<float>(j, i) = -2.5f;
      }
    }
  }
  const JointLine line = DetectJointLine(d, 3.0, 12.0);
  ASSERT_TRUE(line.found);
  EXPECT_NEAR(line.offset, 0.0, kCell);
  EXPECT_NEAR(line.width, 6.0, 1.5 * kCell);
}

TEST(JointLine, ScatteredHolesAreNoGroove) {
  DenseResult d = Slab(0, 0, 0, 0.f, 5);  // no groove
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-85, 85), uy(-45, 45);
  for (int k = 0; k < 150; ++k) Carve(d, ux(rng), uy(rng), 2.0, 1.5, kMissing);
  EXPECT_FALSE(DetectJointLine(d, 3.0, 12.0).found);
}

}  // namespace
}  // namespace jointdq::reconstruct
