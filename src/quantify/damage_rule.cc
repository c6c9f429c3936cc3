#include "quantify/damage_rule.h"

namespace jointdq::quantify {

std::string_view DamageRuleName(DamageRule rule) {
  switch (rule) {
    case DamageRule::kPaper:
      return "paper";
    case DamageRule::kProbability:
      return "probability";
    case DamageRule::kRed:
      break;
  }
  return "red";
}

std::optional<DamageRule> ParseDamageRule(std::string_view name) {
  if (name == "red") return DamageRule::kRed;
  if (name == "paper") return DamageRule::kPaper;
  if (name == "probability") return DamageRule::kProbability;
  return std::nullopt;
}

}  // namespace jointdq::quantify
