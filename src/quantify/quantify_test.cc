#include "quantify/quantify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "testing/analytic_meshes.h"

namespace jointdq::quantify {
namespace {

using testing::kBrightGrey;
using testing::kDamageRed;
using testing::MakeGrid;
using testing::Rectangle;

// 100 x 40 mm slab at 1 mm spacing with a red 30 x 8 mm patch: 240 mm2 of damage.
ColoredMesh SlabWithPatch() {
  return MakeGrid(100, 40, 1.0, {0.0, 0.0}, Rectangle(20, 50, 10, 18, kDamageRed));
}

TEST(Quantify, FlatPatchAreaIsExact) {
  const QuantifyResult r = Quantify(SlabWithPatch(), {});
  EXPECT_NEAR(r.damage_area_mm2, 240.0, 1e-9);
  EXPECT_NEAR(r.damage_planimetric_area_mm2, 240.0, 1e-9);
  EXPECT_EQ(r.faces_damaged, 30u * 8u * 2u);
  EXPECT_EQ(r.faces_total, 100u * 40u * 2u);
  EXPECT_NEAR(r.surface_area_mm2, 4000.0, 1e-9);
  EXPECT_NEAR(r.jdi_percent, 100.0 * 240.0 / (3 * 500 * 25), 1e-12);
  EXPECT_TRUE(r.acceptable);
}

TEST(Quantify, TiltedAndVerticalFacesKeepTheirArea) {
  for (double angle_deg : {17.0, 45.0, 90.0}) {
    SCOPED_TRACE(angle_deg);
    ColoredMesh mesh = SlabWithPatch();
    Eigen::Affine3d t = Eigen::Translation3d(3, -7, 11) *
                        Eigen::AngleAxisd(angle_deg * std::numbers::pi / 180,
                                          Eigen::Vector3d(1, 0.3, 0).normalized());
    testing::Transform(mesh, t);
    const QuantifyResult r = Quantify(mesh, {});
    EXPECT_NEAR(r.damage_area_mm2, 240.0, 1e-9);
    // Seen from above, the patch is foreshortened by the tilt's cosine (a vertical one vanishes).
    const Eigen::Vector3d normal = t.linear() * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(r.damage_planimetric_area_mm2, 240.0 * std::abs(normal.z()), 1e-9);
  }
}

TEST(Quantify, SawcutWallsCountTheirTrueArea) {
  // A red vertical wall 50 mm long and 10 mm deep (a spalled groove face) beside a flat slab.
  ColoredMesh mesh = MakeGrid(50, 20, 1.0, {0.0, 0.0}, Rectangle(-1, -1, -1, -1, kDamageRed));
  ColoredMesh wall = MakeGrid(50, 10, 1.0, {0.0, 0.0}, Rectangle(0, 50, 0, 10, kDamageRed));
  for (Eigen::Vector3d& p : wall.positions) p = {p.x(), 0.0, -p.y()};
  testing::Append(mesh, wall);
  const QuantifyResult r = Quantify(mesh, {});
  EXPECT_NEAR(r.damage_area_mm2, 500.0, 1e-9);
  EXPECT_NEAR(r.damage_planimetric_area_mm2, 0.0, 1e-9);  // a wall has no top-down area
}

TEST(Quantify, SawcutGrooveIsExcludedBelowTheSlabAndInsideItsRim) {
  // A red slab band y in [0, 10] at z = 0 and a red groove wall at y = 0 from z = 0 to -10.
  ColoredMesh mesh = MakeGrid(50, 20, 1.0, {0.0, 0.0}, Rectangle(0, 50, 0, 10, kDamageRed));
  ColoredMesh wall = MakeGrid(50, 10, 1.0, {0.0, 0.0}, Rectangle(0, 50, 0, 10, kDamageRed));
  for (Eigen::Vector3d& p : wall.positions) p = {p.x(), 0.0, -p.y()};
  testing::Append(mesh, wall);
  EXPECT_NEAR(Quantify(mesh, {}).damage_area_mm2, 1000.0, 1e-9);
  QuantifyOptions o;
  o.groove_width_mm = 6;  // |y| < 3 mm: deeper than 2 mm, or nearer the joint than 3 - 1 mm
  const QuantifyResult r = Quantify(mesh, o);
  // The wall at y = 0 goes whole, and so does the slab band's strip y < 2 (a surface bridging
  // the cut); the band's strip in the 1 mm rim, y 2..3, stays.
  EXPECT_NEAR(r.groove_area_mm2, 500.0 + 100.0, 1e-9);
  EXPECT_NEAR(r.groove_damage_area_mm2, 600.0, 1e-9);
  EXPECT_NEAR(r.damage_area_mm2, 400.0, 1e-9);
  EXPECT_EQ(r.faces_in_groove, 2u * 50u * 10u + 2u * 50u * 2u);
  // Sweeps see the same exclusion.
  o.sweep_thresholds = {230};
  EXPECT_NEAR(Quantify(mesh, o).sweep[0].damage_area_mm2, 400.0, 1e-9);
  // A rim as wide as the half width: only what lies deeper than 2 mm is groove: the wall below
  // z = -2 (its centroids from -2.33 mm down); the slab band, although within 3 mm of the
  // joint, stays.
  o.groove_rim_mm = 3;
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 600.0, 1e-9);
  o.groove_rim_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
  o.groove_rim_mm = 1;
  o.groove_width_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(Quantify, SurfaceAboveTheSlabAtTheGrooveIsGroove) {
  // Red strips along a 6 mm groove, 4 mm above the slab: one over its 0.5 mm rim (y 2.5..3, a
  // false ridge where the reconstruction bridged the cut), one within the 1 mm margin beyond
  // its half width (y 3.2..3.7) and one well beyond it (y 6..7: not at the groove); and a red
  // strip in the rim at slab level (y 2.5..3, z = 0.5: under the 1 mm limit).
  ColoredMesh mesh = MakeGrid(50, 20, 1.0, {0.0, -10.0}, Rectangle(-1, -1, -1, -1, kDamageRed));
  auto strip = [&](double y0, double dy, double z) {
    ColoredMesh s = MakeGrid(50, 1, 1.0, {0.0, 0.0}, Rectangle(0, 50, 0, 1, kDamageRed));
    for (Eigen::Vector3d& p : s.positions) p = {p.x(), y0 + dy * p.y(), z};
    testing::Append(mesh, s);
  };
  strip(2.5, 0.5, 4.0);
  strip(3.2, 0.5, 4.0);
  strip(6.0, 1.0, 4.0);
  strip(2.5, 0.5, 0.5);
  QuantifyOptions o;
  o.groove_width_mm = 6;
  o.groove_rim_mm = 0.5;  // the rim rule alone keeps all four strips
  o.groove_max_height_mm = 0;
  QuantifyResult r = Quantify(mesh, o);
  EXPECT_NEAR(r.damage_area_mm2, 25 + 25 + 50 + 25, 1e-9);
  EXPECT_NEAR(r.groove_damage_area_mm2, 0, 1e-9);
  o.groove_max_height_mm = 1;  // the default, with a 1 mm margin
  r = Quantify(mesh, o);
  EXPECT_NEAR(r.damage_area_mm2, 50 + 25, 1e-9);
  EXPECT_NEAR(r.groove_damage_area_mm2, 25 + 25, 1e-9);
  // Without a groove (width 0, as with --count-groove) the rule is off as well.
  o.groove_width_mm = 0;
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 25 + 25 + 50 + 25, 1e-9);
  o.groove_max_height_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
  o.groove_max_height_mm = 1;
  o.groove_height_margin_mm = std::nan("");
  EXPECT_THROW(o.Check(), InputError);
}

TEST(Quantify, OnlyTheWindowAlongTheJointIsMeasured) {
  // A 100 x 20 mm slab, red over x 10..30 and 70..90.
  ColoredMesh mesh = MakeGrid(100, 20, 1.0, {0.0, 0.0}, Rectangle(10, 30, 0, 20, kDamageRed));
  const ColoredMesh red2 = MakeGrid(100, 20, 1.0, {0.0, 0.0}, Rectangle(70, 90, 0, 20, kDamageRed));
  for (size_t v = 0; v < mesh.colors.size(); ++v) {
    if (red2.colors[v] == kDamageRed) mesh.colors[v] = kDamageRed;
  }
  QuantifyOptions o;
  o.sweep_thresholds = {230};
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 800.0, 1e-9);
  o.window_x_from = 0;
  o.window_x_to = 50;
  const QuantifyResult r = Quantify(mesh, o);
  EXPECT_NEAR(r.damage_area_mm2, 400.0, 1e-9);
  EXPECT_NEAR(r.sweep[0].damage_area_mm2, 400.0, 1e-9);
  EXPECT_NEAR(r.surface_area_mm2, 1000.0, 1e-9);
  EXPECT_NEAR(r.outside_window_area_mm2, 1000.0, 1e-9);
  EXPECT_EQ(r.faces_outside_window, 2u * 50u * 20u);
  ASSERT_EQ(r.regions.size(), 1u);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (!r.face_is_damage[f]) continue;
    for (std::uint32_t v : mesh.triangles[f]) EXPECT_LE(mesh.positions[v].x(), 50.0);
  }
  o.window_x_to = 0;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(Quantify, WindowCoverageCountsTheMillimetresWithSurfaceNearTheJoint) {
  // Surface along x 0..300 within 20 mm of the joint, and a strip beyond it out to x 400.
  ColoredMesh mesh = MakeGrid(300, 40, 1.0, {0.0, -20.0}, Rectangle(0, 0, 0, 0, kDamageRed));
  testing::Append(mesh, MakeGrid(100, 10, 1.0, {300.0, 40.0}, Rectangle(0, 0, 0, 0, kDamageRed)));
  QuantifyOptions o;
  EXPECT_EQ(Quantify(mesh, o).window_covered_mm, 0.0);  // no window: the whole mesh
  o.window_x_from = -100;
  o.window_x_to = 400;
  EXPECT_NEAR(Quantify(mesh, o).window_covered_mm, 300.0, 1e-9);
  o.window_x_from = 50.5;
  o.window_x_to = 250.25;
  EXPECT_NEAR(Quantify(mesh, o).window_covered_mm, 199.75, 1e-9);
  // In metres the same mesh covers the same millimetres.
  testing::Transform(mesh, Eigen::Affine3d(Eigen::Scaling(0.001)));
  o.scale_to_mm = 1000;
  o.window_x_from = -0.1;
  o.window_x_to = 0.4;
  EXPECT_NEAR(Quantify(mesh, o).window_covered_mm, 300.0, 1e-9);
}

// A 100 x 60 mm slab (y from -30 to 30) at 1 mm spacing with a 4 mm sawcut groove 10 mm deep
// along y = 0 and two 5 mm deep pits at y 5..20: pit A (x 20..40) red over x 20..28 only, and
// pit B (x 60..80) not red at all. A 2 mm wide channel 5 mm deep joins pit A to the groove.
ColoredMesh SlabWithPits() {
  ColoredMesh mesh = MakeGrid(100, 60, 1.0, {0.0, -30.0}, Rectangle(20, 28, 5, 20, kDamageRed));
  for (Eigen::Vector3d& p : mesh.positions) {
    const double x = p.x(), y = p.y();
    if (std::abs(y) <= 2) p.z() = -10;
    if (y >= 5 && y <= 20 && ((x >= 20 && x <= 40) || (x >= 60 && x <= 80))) p.z() = -5;
    if (x >= 30 && x <= 32 && y > 2 && y < 5) p.z() = -5;
  }
  return mesh;
}

TEST(Quantify, DamageGrowsOverTheDepressionItTouches) {
  const ColoredMesh mesh = SlabWithPits();
  QuantifyOptions o;
  o.groove_width_mm = 4;
  const QuantifyResult paper = Quantify(mesh, o);
  EXPECT_NEAR(paper.damage_area_mm2, 8.0 * 15.0, 1e-9);  // the red faces of pit A's floor
  EXPECT_EQ(paper.faces_grown, 0u);

  o.grow_depth_mm = 2;
  o.grow_groove_margin_mm = 2;
  o.sweep_thresholds = {230, 250};
  const QuantifyResult r = Quantify(mesh, o);
  // Pit A's whole floor (20 x 15 mm) plus the channel beyond the groove's half width and the
  // 2 mm margin (y 4..5, x 30..32, and the half cell beside it whose third corner is in the
  // pit); not pit B, which nothing red touches, and not the groove.
  EXPECT_NEAR(r.damage_area_mm2, 300.0 + 2.5, 1e-9);
  EXPECT_NEAR(r.grown_area_mm2, 302.5 - 120.0, 1e-9);
  EXPECT_EQ(r.faces_damaged, paper.faces_damaged + r.faces_grown);
  EXPECT_NEAR(r.slab_z_mm[0], 0.0, 1e-12);
  EXPECT_NEAR(r.slab_z_mm[1], 0.0, 1e-12);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (!r.face_is_damage[f]) continue;
    const auto& t = mesh.triangles[f];
    const double y =
        (mesh.positions[t[0]].y() + mesh.positions[t[1]].y() + mesh.positions[t[2]].y()) / 3;
    EXPECT_GE(y, 4.0);
  }
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_NEAR(r.regions[0].bbox_max_mm.x(), 40.0, 1e-9);
  // The sweep grows the same way; above 255 nothing is red, so nothing grows.
  ASSERT_EQ(r.sweep.size(), 2u);
  EXPECT_NEAR(r.sweep[0].damage_area_mm2, r.damage_area_mm2, 1e-9);
  EXPECT_EQ(r.sweep[0].faces_damaged, r.faces_damaged);
  EXPECT_NEAR(r.sweep[1].damage_area_mm2, r.damage_area_mm2, 1e-9);

  // Deeper than the pits: nothing grows.
  o.grow_depth_mm = 6;
  EXPECT_NEAR(Quantify(mesh, o).damage_area_mm2, 120.0, 1e-9);
  // Without the groove's width the growth runs down the channel and along the whole groove.
  o.grow_depth_mm = 2;
  o.groove_width_mm = 0;
  o.grow_groove_margin_mm = 0;
  EXPECT_GT(Quantify(mesh, o).damage_area_mm2, 302.5 + 100.0 * 3);
  o.grow_depth_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(Quantify, DamageGrowthMeasuresDepthFromEachSidesSlab) {
  // The y < 0 slab sits 3 mm lower (faulting): with a 2 mm growth depth its whole surface must
  // not count as depressed.
  ColoredMesh mesh = MakeGrid(60, 60, 1.0, {0.0, -30.0}, Rectangle(10, 20, -20, -10, kDamageRed));
  for (Eigen::Vector3d& p : mesh.positions) {
    if (p.y() < 0) p.z() = -3;
  }
  QuantifyOptions o;
  o.groove_width_mm = 4;
  o.grow_depth_mm = 2;
  const QuantifyResult r = Quantify(mesh, o);
  EXPECT_NEAR(r.slab_z_mm[0], -3.0, 1e-12);
  EXPECT_NEAR(r.slab_z_mm[1], 0.0, 1e-12);
  EXPECT_NEAR(r.damage_area_mm2, 100.0, 1e-9);
  EXPECT_EQ(r.faces_grown, 0u);
}

TEST(Quantify, UnitsScaleAreasQuadratically) {
  ColoredMesh mesh = SlabWithPatch();
  testing::Transform(mesh, Eigen::Affine3d(Eigen::Scaling(0.001)));  // now in metres
  QuantifyOptions options;
  options.scale_to_mm = 1000.0;
  const QuantifyResult r = Quantify(mesh, options);
  EXPECT_NEAR(r.damage_area_mm2, 240.0, 1e-6);
  EXPECT_NEAR(r.damage_planimetric_area_mm2, 240.0, 1e-6);
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_NEAR(r.regions[0].bbox_min_mm.x(), 20.0, 1e-9);
  EXPECT_NEAR(r.regions[0].bbox_max_mm.y(), 18.0, 1e-9);
}

TEST(Quantify, PaperRuleAlsoCountsBrightGreyConcrete) {
  // Red patch 240 mm2 plus a bright grey patch of 10 x 10 mm.
  auto red = Rectangle(20, 50, 10, 18, kDamageRed);
  auto grey = Rectangle(70, 80, 20, 30, kBrightGrey);
  ColoredMesh mesh = MakeGrid(100, 40, 1.0, {0.0, 0.0}, [&](double x, double y) {
    const Rgb8 g = grey(x, y);
    return g == kBrightGrey ? g : red(x, y);
  });
  QuantifyOptions red_rule;
  QuantifyOptions paper_rule;
  paper_rule.rule = DamageRule::kPaper;
  EXPECT_NEAR(Quantify(mesh, red_rule).damage_area_mm2, 240.0, 1e-9);
  EXPECT_NEAR(Quantify(mesh, paper_rule).damage_area_mm2, 340.0, 1e-9);
  EXPECT_EQ(Quantify(mesh, paper_rule).regions.size(), 2u);
}

TEST(Quantify, ThresholdSweepMatchesSingleRuns) {
  // Three patches of averaged reds: R = 200 (100 mm2), 220 (200 mm2), 240 (300 mm2).
  ColoredMesh mesh = MakeGrid(100, 40, 1.0, {0.0, 0.0}, [](double x, double y) {
    if (y >= 5 && y <= 15 && x >= 0 && x <= 10) return Rgb8{200, 0, 0};
    if (y >= 5 && y <= 15 && x >= 30 && x <= 50) return Rgb8{220, 10, 10};
    if (y >= 5 && y <= 15 && x >= 70 && x <= 100) return Rgb8{240, 5, 5};
    return testing::kConcreteGrey;
  });
  QuantifyOptions options;
  options.sweep_thresholds = {190, 210, 230, 250};
  const QuantifyResult r = Quantify(mesh, options);
  ASSERT_EQ(r.sweep.size(), 4u);
  // The red rule also needs max(G, B) < 255 - t: at t = 230, G = 10 fails but G = 5 passes.
  const double expected[] = {600.0, 500.0, 300.0, 0.0};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r.sweep[i].threshold, options.sweep_thresholds[i]);
    EXPECT_NEAR(r.sweep[i].damage_area_mm2, expected[i], 1e-9) << r.sweep[i].threshold;
    QuantifyOptions single;
    single.threshold = options.sweep_thresholds[i];
    const QuantifyResult s = Quantify(mesh, single);
    EXPECT_NEAR(s.damage_area_mm2, r.sweep[i].damage_area_mm2, 1e-9);
    EXPECT_NEAR(s.jdi_percent, r.sweep[i].jdi_percent, 1e-12);
    EXPECT_EQ(s.faces_damaged, r.sweep[i].faces_damaged);
  }
  EXPECT_NEAR(r.damage_area_mm2, 300.0, 1e-9);
}

TEST(Quantify, FaceNeedsAllThreeVerticesRed) {
  ColoredMesh m;
  m.positions = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {10, 10, 0}};
  m.colors = {kDamageRed, kDamageRed, kDamageRed, testing::kConcreteGrey};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  const QuantifyResult r = Quantify(m, {});
  EXPECT_EQ(r.faces_damaged, 1u);
  EXPECT_NEAR(r.damage_area_mm2, 50.0, 1e-12);
}

TEST(Quantify, AcceptanceIsStrictlyBelowTheLimit) {
  // 1125 mm2 on L = 500, Dmax = 25 is JDI = 3 % exactly: not acceptable.
  ColoredMesh mesh = MakeGrid(75, 15, 1.0, {0, 0}, Rectangle(0, 75, 0, 15, kDamageRed));
  const QuantifyResult r = Quantify(mesh, {});
  EXPECT_NEAR(r.jdi_percent, 3.0, 1e-12);
  EXPECT_FALSE(r.acceptable);
  QuantifyOptions longer;
  longer.length_mm = 1000.0;
  EXPECT_TRUE(Quantify(mesh, longer).acceptable);
}

TEST(Quantify, JdiFormula) {
  EXPECT_DOUBLE_EQ(JdiPercent(375.0, 500.0, 25.0), 1.0);
  EXPECT_DOUBLE_EQ(JdiPercent(375.0, 250.0, 25.0), 2.0);
  EXPECT_DOUBLE_EQ(JdiPercent(0.0, 500.0, 19.0), 0.0);
}

TEST(Quantify, OptionsAreChecked) {
  auto bad = [](auto edit) {
    QuantifyOptions o;
    edit(o);
    return o;
  };
  EXPECT_THROW(bad([](auto& o) { o.length_mm = 0; }).Check(), InputError);
  EXPECT_THROW(bad([](auto& o) { o.dmax_mm = -25; }).Check(), InputError);
  EXPECT_THROW(bad([](auto& o) { o.dmax_mm = std::nan(""); }).Check(), InputError);
  EXPECT_THROW(bad([](auto& o) { o.threshold = 256; }).Check(), InputError);
  EXPECT_THROW(bad([](auto& o) { o.sweep_thresholds = {190, -1}; }).Check(), InputError);
  EXPECT_THROW(bad([](auto& o) { o.scale_to_mm = 0; }).Check(), InputError);
  EXPECT_NO_THROW(QuantifyOptions{}.Check());
}

TEST(PaintDamageGreen, DamagedFacesGreenOthersUnchanged) {
  const ColoredMesh mesh = SlabWithPatch();
  const QuantifyResult r = Quantify(mesh, {});
  const ColoredMesh out = PaintDamageGreen(mesh, r.face_is_damage);
  ASSERT_EQ(out.num_triangles(), mesh.num_triangles());
  constexpr Rgb8 kGreen{0, 255, 0};
  for (size_t f = 0; f < out.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Rgb8 c = out.colors[out.triangles[f][k]];
      if (r.face_is_damage[f]) {
        EXPECT_EQ(c, kGreen);
      } else {
        EXPECT_EQ(c, mesh.colors[mesh.triangles[f][k]]);
      }
      EXPECT_EQ(out.positions[out.triangles[f][k]], mesh.positions[mesh.triangles[f][k]]);
    }
  }
  // Nothing is red any more, and the geometry is unchanged.
  const QuantifyResult again = Quantify(out, {});
  EXPECT_EQ(again.faces_damaged, 0u);
  EXPECT_NEAR(again.surface_area_mm2, r.surface_area_mm2, 1e-9);
}

// A plan of `cell` mm over [0, w] x [0, h] mm, grey, red inside [x0, x1] x [y0, y1].
PlanMap PlanWithRed(double w, double h, double cell, double x0, double x1, double y0, double y1) {
  PlanMap plan;
  plan.cell_mm = cell;
  plan.width = static_cast<int>(w / cell) + 1;
  plan.height = static_cast<int>(h / cell) + 1;
  const size_t n = static_cast<size_t>(plan.width) * static_cast<size_t>(plan.height);
  plan.colors.assign(n, testing::kConcreteGrey);
  plan.seen.assign(n, 1);
  plan.damage.assign(n, 0.f);
  for (int gy = 0; gy < plan.height; ++gy) {
    for (int gx = 0; gx < plan.width; ++gx) {
      const double x = gx * cell, y = gy * cell;
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1) {
        const size_t c =
            static_cast<size_t>(gy) * static_cast<size_t>(plan.width) + static_cast<size_t>(gx);
        plan.colors[c] = kDamageRed;
        plan.damage[c] = 0.9f;
      }
    }
  }
  return plan;
}

TEST(Quantify, ThePlanDecidesFacesByTheirCentres) {
  // The vertices say nothing (grey); the plan's red 30 x 8 mm patch decides.
  const ColoredMesh grey =
      MakeGrid(100, 40, 1.0, {0.0, 0.0}, [](double, double) { return testing::kConcreteGrey; });
  const PlanMap plan = PlanWithRed(100, 40, 0.25, 20, 50, 10, 18);
  QuantifyOptions o;
  o.plan = &plan;
  const QuantifyResult r = Quantify(grey, o);
  EXPECT_NEAR(r.damage_area_mm2, 240.0, 1e-9);
  EXPECT_EQ(r.faces_damaged, 30u * 8u * 2u);
  // A spot narrower than two faces: three red vertices never meet, the face centres do.
  const PlanMap spot = PlanWithRed(100, 40, 0.25, 20.5, 21.5, 10.25, 10.75);
  o.plan = &spot;
  EXPECT_GT(Quantify(grey, o).damage_area_mm2, 0.0);
  // Red vertices over a grey plan are not damage; without the plan they are.
  const PlanMap none = PlanWithRed(100, 40, 0.25, 1, 0, 1, 0);
  o.plan = &none;
  EXPECT_EQ(Quantify(SlabWithPatch(), o).faces_damaged, 0u);
  o.plan = nullptr;
  EXPECT_EQ(Quantify(SlabWithPatch(), o).faces_damaged, 30u * 8u * 2u);
  // The probability rule reads the plan's damage.
  o.plan = &plan;
  o.rule = DamageRule::kProbability;
  ColoredMesh with_damage = grey;
  with_damage.damage.assign(grey.positions.size(), 0.f);
  EXPECT_NEAR(Quantify(with_damage, o).damage_area_mm2, 240.0, 1e-9);
}

TEST(Quantify, UnseenPlanCellsAreNoDamageAndAMalformedPlanIsRefused) {
  PlanMap plan = PlanWithRed(100, 40, 0.5, 20, 50, 10, 18);
  std::fill(plan.seen.begin(), plan.seen.end(), 0);
  QuantifyOptions o;
  o.plan = &plan;
  EXPECT_EQ(Quantify(SlabWithPatch(), o).faces_damaged, 0u);
  PlanMap broken = plan;
  broken.colors.pop_back();
  o.plan = &broken;
  EXPECT_THROW(o.Check(), InputError);
  PlanMap no_damage = PlanWithRed(100, 40, 0.5, 20, 50, 10, 18);
  no_damage.damage.clear();
  o.plan = &no_damage;
  EXPECT_NO_THROW(o.Check());
  o.rule = DamageRule::kProbability;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace jointdq::quantify
