#include "quantify/damage_rule.h"

#include <gtest/gtest.h>

namespace jointdq::quantify {
namespace {

TEST(DamageRule, RedRuleNeedsHighRedAndLowOthers) {
  EXPECT_TRUE(IsDamageColor({255, 0, 0}, 230, DamageRule::kRed));
  EXPECT_TRUE(IsDamageColor({231, 24, 24}, 230, DamageRule::kRed));
  EXPECT_FALSE(IsDamageColor({230, 0, 0}, 230, DamageRule::kRed));   // R > t is strict
  EXPECT_FALSE(IsDamageColor({255, 25, 0}, 230, DamageRule::kRed));  // G must be < 255 - t
  EXPECT_FALSE(IsDamageColor({255, 0, 25}, 230, DamageRule::kRed));
  EXPECT_FALSE(IsDamageColor({245, 245, 245}, 230, DamageRule::kRed));  // bright grey
}

TEST(DamageRule, PaperRuleLooksAtRedOnly) {
  EXPECT_TRUE(IsDamageColor({245, 245, 245}, 230, DamageRule::kPaper));
  EXPECT_TRUE(IsDamageColor({231, 200, 0}, 230, DamageRule::kPaper));
  EXPECT_FALSE(IsDamageColor({230, 0, 0}, 230, DamageRule::kPaper));
}

TEST(DamageRule, ScoreIsTheThresholdBoundary) {
  for (int r = 0; r < 256; r += 5) {
    for (int g = 0; g < 256; g += 5) {
      const Rgb8 c{static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g), 7};
      for (int t = 0; t < 256; t += 3) {
        const bool red_rule = r > t && std::max(g, 7) < 255 - t;
        EXPECT_EQ(IsDamageColor(c, t, DamageRule::kRed), red_rule);
        EXPECT_EQ(IsDamageColor(c, t, DamageRule::kPaper), r > t);
      }
    }
  }
}

TEST(DamageRule, Names) {
  EXPECT_EQ(ParseDamageRule("red"), DamageRule::kRed);
  EXPECT_EQ(ParseDamageRule("paper"), DamageRule::kPaper);
  EXPECT_FALSE(ParseDamageRule("blue").has_value());
  EXPECT_EQ(DamageRuleName(DamageRule::kPaper), "paper");
}

}  // namespace
}  // namespace jointdq::quantify
