#include "quantify/quantify_json.h"

#include <gtest/gtest.h>

#include "testing/analytic_meshes.h"

namespace jointdq::quantify {
namespace {

TEST(QuantifyJson, HasTheDocumentedKeys) {
  const ColoredMesh mesh =
      testing::MakeGrid(20, 20, 1.0, {0, 0}, testing::Rectangle(2, 6, 2, 4, testing::kDamageRed));
  QuantifyOptions options;
  options.sweep_thresholds = {190, 250};
  const nlohmann::json j = QuantifyReportJson(Quantify(mesh, options), options, "m.ply");
  for (const char* key :
       {"damage_area_mm2", "jdi_percent", "acceptable", "threshold", "rule", "faces_total",
        "faces_damaged", "length_mm", "dmax_mm", "components", "sweep", "schema"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_DOUBLE_EQ(j["damage_area_mm2"].get<double>(), 8.0);
  EXPECT_EQ(j["rule"], "red");
  ASSERT_EQ(j["components"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["components"][0]["area_mm2"].get<double>(), 8.0);
  EXPECT_DOUBLE_EQ(j["components"][0]["planimetric_area_mm2"].get<double>(), 8.0);
  EXPECT_EQ(j["components"][0]["bbox_max_mm"], nlohmann::json({6.0, 4.0, 0.0}));
  ASSERT_EQ(j["sweep"].size(), 2u);
  EXPECT_EQ(j["sweep"][1]["threshold"], 250);
  EXPECT_DOUBLE_EQ(j["sweep"][1]["damage_area_mm2"].get<double>(), 8.0);
  EXPECT_FALSE(j.contains("window"));
  options.window_x_from = 5;
  options.window_x_to = 15;
  const nlohmann::json w = QuantifyReportJson(Quantify(mesh, options), options, "m.ply");
  EXPECT_DOUBLE_EQ(w["window"]["covered_mm"].get<double>(), 10.0);
}

}  // namespace
}  // namespace jointdq::quantify
