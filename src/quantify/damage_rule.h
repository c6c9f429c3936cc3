// The colour rule that decides whether a mesh vertex carries the colour-masked damage red.
//
// The paper (Tran & Roesler, section 2.3) counts a vertex as damage when its red channel exceeds
// a threshold t (best t = 230). Bright grey concrete also has R > 230, so jointdq's default rule
// also requires the other channels to be low: R > t and max(G, B) < 255 - t.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "io/colored_mesh.h"

namespace jointdq::quantify {

enum class DamageRule {
  kRed,    // R > t and max(G, B) < 255 - t (default)
  kPaper,  // R > t, as in the paper
  // Not a colour rule: the mesh's fused per-vertex damage probability (ColoredMesh::damage),
  // scored 0-255 so the threshold machinery is shared (see QuantifyOptions::min_probability).
  kProbability,
};

[[nodiscard]] std::string_view DamageRuleName(DamageRule rule);
[[nodiscard]] std::optional<DamageRule> ParseDamageRule(std::string_view name);

// The largest threshold at which `color` still is damage, plus one: a vertex is damage at
// threshold t exactly when t < DamageScore(color, rule). This turns every threshold (and a whole
// sweep) into one comparison per face.
// (Colour rules only; kProbability scores come from ProbabilityScore.)
[[nodiscard]] inline int DamageScore(Rgb8 color, DamageRule rule) {
  if (rule == DamageRule::kPaper) return color.r;
  const int other = color.g > color.b ? color.g : color.b;
  const int low_others = 255 - other;
  return color.r < low_others ? color.r : low_others;
}

// A damage probability p in [0, 1] as a 0-255 score: damage at probability >= p_min exactly when
// ProbabilityThreshold(p_min) < ProbabilityScore(p).
[[nodiscard]] inline int ProbabilityScore(float p) {
  const float c = p < 0.0f ? 0.0f : (p > 1.0f ? 1.0f : p);
  return static_cast<int>(c * 255.0f + 0.5f);
}
[[nodiscard]] inline int ProbabilityThreshold(double p_min) {
  return ProbabilityScore(static_cast<float>(p_min)) - 1;
}

[[nodiscard]] inline bool IsDamageColor(Rgb8 color, int threshold, DamageRule rule) {
  return threshold < DamageScore(color, rule);
}

}  // namespace jointdq::quantify
