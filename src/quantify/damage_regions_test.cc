#include "quantify/damage_regions.h"

#include <gtest/gtest.h>

#include <cmath>

#include "quantify/quantify.h"
#include "testing/analytic_meshes.h"

namespace jointdq::quantify {
namespace {

using testing::kDamageRed;

TEST(DamageRegions, SeparatePatchesSortedByArea) {
  auto a = testing::Rectangle(5, 10, 5, 10, kDamageRed);   // 25 mm2
  auto b = testing::Rectangle(30, 50, 0, 10, kDamageRed);  // 200 mm2
  ColoredMesh mesh = testing::MakeGrid(60, 20, 1.0, {0, 0}, [&](double x, double y) {
    return a(x, y) == kDamageRed ? kDamageRed : b(x, y);
  });
  const QuantifyResult r = Quantify(mesh, {});
  ASSERT_EQ(r.regions.size(), 2u);
  EXPECT_NEAR(r.regions[0].area_mm2, 200.0, 1e-9);
  EXPECT_NEAR(r.regions[1].area_mm2, 25.0, 1e-9);
  EXPECT_EQ(r.regions[1].num_faces, 50u);
  EXPECT_EQ(r.regions[0].bbox_min_mm, Eigen::Vector3d(30, 0, 0));
  EXPECT_EQ(r.regions[0].bbox_max_mm, Eigen::Vector3d(50, 10, 0));
}

TEST(DamageRegions, EachRegionKnowsItsAreaSeenFromAbove) {
  // A 10 x 10 mm red patch on a slope rising 2 mm per mm along x: 3D area sqrt(5) x plan.
  ColoredMesh mesh =
      testing::MakeGrid(20, 20, 1.0, {0, 0}, testing::Rectangle(0, 10, 0, 10, kDamageRed));
  for (Eigen::Vector3d& p : mesh.positions) p.z() = 2 * p.x();
  const QuantifyResult r = Quantify(mesh, {});
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_NEAR(r.regions[0].planimetric_area_mm2, 100.0, 1e-9);
  EXPECT_NEAR(r.regions[0].area_mm2, 100.0 * std::sqrt(5.0), 1e-9);
}

TEST(DamageRegions, FacesWithSplitVerticesStillConnect) {
  // Every face has its own three vertices (as texture-split meshes do).
  ColoredMesh grid =
      testing::MakeGrid(10, 10, 1.0, {0, 0}, testing::Rectangle(0, 10, 0, 10, kDamageRed));
  ColoredMesh split;
  for (const Triangle& t : grid.triangles) {
    const auto base = static_cast<std::uint32_t>(split.positions.size());
    for (std::uint32_t v : t) {
      split.positions.push_back(grid.positions[v]);
      split.colors.push_back(grid.colors[v]);
    }
    split.triangles.push_back({base, base + 1, base + 2});
  }
  const QuantifyResult r = Quantify(split, {});
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_NEAR(r.regions[0].area_mm2, 100.0, 1e-9);
}

}  // namespace
}  // namespace jointdq::quantify
