#include "quantify/damage_rule.h"

namespace jointdq {

std::string_view DamageRuleName(DamageRule rule) {
  return rule == DamageRule::kPaper ? "paper" : "red";
}

std::optional<DamageRule> ParseDamageRule(std::string_view name) {
  if (name == "red") return DamageRule::kRed;
  if (name == "paper") return DamageRule::kPaper;
  return std::nullopt;
}

}  // namespace jointdq
