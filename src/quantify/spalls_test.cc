#include "quantify/spalls.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "quantify/quantify.h"
#include "testing/analytic_meshes.h"

namespace jointdq::quantify {
namespace {

using testing::kDamageRed;

// A flat slab from y = -20 to 20 with a red box [x0, x1] x [y0, y1] pushed down to `depth`.
ColoredMesh Pit(double x0, double x1, double y0, double y1, double depth) {
  ColoredMesh mesh =
      testing::MakeGrid(100, 40, 1.0, {0, -20}, testing::Rectangle(x0, x1, y0, y1, kDamageRed));
  for (Eigen::Vector3d& p : mesh.positions) {
    if (p.x() > x0 && p.x() < x1 && p.y() > y0 && p.y() < y1) p.z() = -depth;
  }
  return mesh;
}

TEST(Spalls, MeasuresLengthWidthDepthVolume) {
  const ColoredMesh mesh = Pit(10, 50, 2, 12, 4.0);  // 40 mm long, 10 mm wide, 4 mm deep
  const QuantifyResult q = Quantify(mesh, {});
  const SpallSummary s = MeasureSpalls(mesh, q.regions, {});
  ASSERT_EQ(s.spalls.size(), 1u);
  const Spall& sp = s.spalls[0];
  EXPECT_EQ(sp.id, 1);
  EXPECT_EQ(sp.side, "+y");
  EXPECT_DOUBLE_EQ(sp.x_from_mm, 10);
  EXPECT_DOUBLE_EQ(sp.length_mm, 40);
  EXPECT_DOUBLE_EQ(sp.width_mm, 10);
  EXPECT_DOUBLE_EQ(sp.max_depth_mm, 4.0);
  EXPECT_NEAR(sp.area_mm2, q.damage_area_mm2, 1e-9);
  // Inner box 38 x 8 at full depth plus the sloped rim at half depth on average.
  EXPECT_GT(sp.volume_mm3, 38 * 8 * 4.0);
  EXPECT_LT(sp.volume_mm3, 40 * 10 * 4.0);
  EXPECT_EQ(sp.severity, SpallSeverity::kLow);
}

TEST(Spalls, DepthIsMeasuredBesideTheSawcutGroove) {
  // A 3 mm deep spall at the rim of a 30 mm deep, 4 mm wide groove; the masks painted the
  // groove red too. The groove's faces are not damage, but the spall's faces at the rim reach
  // down the groove's wall.
  ColoredMesh mesh =
      testing::MakeGrid(100, 40, 1.0, {0, -20}, testing::Rectangle(10, 50, -2, 12, kDamageRed));
  for (Eigen::Vector3d& p : mesh.positions) {
    if (std::abs(p.y()) <= 2) p.z() = -30;
    if (p.x() > 10 && p.x() < 50 && p.y() > 2 && p.y() < 12) p.z() = -3;
  }
  QuantifyOptions qo;
  qo.groove_width_mm = 5;
  const QuantifyResult q = Quantify(mesh, qo);
  ASSERT_GT(q.damage_area_mm2, 0);
  const SpallSummary beside = MeasureSpalls(mesh, q.regions, {}, qo.groove_width_mm);
  ASSERT_EQ(beside.spalls.size(), 1u);
  EXPECT_DOUBLE_EQ(beside.spalls[0].max_depth_mm, 3.0);
  // Without the groove's width the wall's foot counts as the spall's depth.
  const SpallSummary all = MeasureSpalls(mesh, q.regions, {});
  EXPECT_DOUBLE_EQ(all.spalls[0].max_depth_mm, 30.0);
}

TEST(Spalls, ADenseSurfaceOutlierIsNotTheSpallsDepth) {
  // A 4 mm deep spall whose reconstruction has one vertex 30 mm down.
  ColoredMesh mesh = Pit(10, 50, 2, 12, 4.0);
  for (Eigen::Vector3d& p : mesh.positions) {
    if (std::abs(p.x() - 30) < 0.1 && std::abs(p.y() - 7) < 0.1) p.z() = -30;
  }
  const SpallSummary s = MeasureSpalls(mesh, Quantify(mesh, {}).regions, {});
  ASSERT_EQ(s.spalls.size(), 1u);
  EXPECT_DOUBLE_EQ(s.spalls[0].max_depth_mm, 4.0);
}

TEST(Spalls, SideAndSeverityClasses) {
  ColoredMesh mesh = Pit(10, 50, -15, -1, 16.0);  // deeper than 13 mm -> not low
  const QuantifyResult q = Quantify(mesh, {});
  const SpallSummary s = MeasureSpalls(mesh, q.regions, {});
  ASSERT_EQ(s.spalls.size(), 1u);
  EXPECT_EQ(s.spalls[0].side, "-y");
  EXPECT_DOUBLE_EQ(s.spalls[0].width_mm, 14);
  EXPECT_EQ(s.spalls[0].severity, SpallSeverity::kMedium);

  const ColoredMesh both = Pit(10, 50, -5, 5, 2.0);
  const SpallSummary sb = MeasureSpalls(both, Quantify(both, {}).regions, {});
  ASSERT_EQ(sb.spalls.size(), 1u);
  EXPECT_EQ(sb.spalls[0].side, "both");

  SeverityOptions o;
  EXPECT_EQ(ClassifySpall(100, 20, 5, o), SpallSeverity::kLow);
  EXPECT_EQ(ClassifySpall(100, 30, 5, o), SpallSeverity::kMedium);
  EXPECT_EQ(ClassifySpall(700, 30, 5, o), SpallSeverity::kHigh);
  EXPECT_EQ(ClassifySpall(100, 120, 5, o), SpallSeverity::kHigh);
  o.low_max_width_mm = 35;
  EXPECT_EQ(ClassifySpall(100, 30, 5, o), SpallSeverity::kLow);
}

TEST(Spalls, SmallRegionsAreSpecks) {
  const ColoredMesh mesh = Pit(10, 12, 2, 4, 1.0);  // 4 mm2
  const SpallSummary s = MeasureSpalls(mesh, Quantify(mesh, {}).regions, {});
  EXPECT_TRUE(s.spalls.empty());
  EXPECT_EQ(s.specks, 1);
  EXPECT_NEAR(s.specks_area_mm2, Quantify(mesh, {}).damage_area_mm2, 1e-9);
}

TEST(Spalls, OptionsChecked) {
  SeverityOptions o;
  o.low_max_depth_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.medium_max_width_mm = 10;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(QuantifyProbability, UsesFusedProbability) {
  ColoredMesh mesh =
      testing::MakeGrid(10, 10, 1.0, {0, 0}, testing::Rectangle(0, 10, 0, 10, kDamageRed));
  mesh.damage.assign(mesh.positions.size(), 0.2f);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    if (mesh.positions[v].x() <= 5) mesh.damage[v] = 0.5f;
  }
  QuantifyOptions o;
  o.rule = DamageRule::kProbability;
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 50.0, 1e-9);  // p >= 0.5 on x <= 5
  o.min_probability = 0.6;
  EXPECT_EQ(Quantify(mesh, o).damage_area_mm2, 0.0);
  o.min_probability = 0.1;
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 100.0, 1e-9);
  mesh.damage.clear();
  EXPECT_THROW((void)Quantify(mesh, o), InputError);
  o.min_probability = 0;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace jointdq::quantify

namespace jointdq::quantify {
namespace {

TEST(QuantifyExclusion, FacesInsideQuadsAreNotDamage) {
  const ColoredMesh mesh =
      testing::MakeGrid(20, 10, 1.0, {0, 0}, testing::Rectangle(0, 20, 0, 10, testing::kDamageRed));
  QuantifyOptions o;
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 200.0, 1e-9);
  // A 10 x 10 square, given clockwise, rotated corner order.
  o.excluded_quads.push_back({Eigen::Vector2d(10, 10), Eigen::Vector2d(20, 10),
                              Eigen::Vector2d(20, 0), Eigen::Vector2d(10, 0)});
  const QuantifyResult r = Quantify(mesh, o);
  EXPECT_NEAR(r.damage_area_mm2, 100.0, 1e-9);
  EXPECT_NEAR(r.excluded_area_mm2, 100.0, 1e-9);
  EXPECT_EQ(r.faces_excluded, 200u);
  const auto big = ScaleQuad(o.excluded_quads[0], 2.0);
  EXPECT_TRUE(big[0].isApprox(Eigen::Vector2d(5, 15)));
}

}  // namespace
}  // namespace jointdq::quantify
