// Segmentation metrics for damage masks, by area.
//
// The paper (Tran & Roesler, Eqs. 2-3) scores damage detection by recall = TP / GT and
// error = FP / GT, where GT = TP + FN is the true damage area; error can exceed 100 %.
// IoU and F1 are added because they are what segmentation users compare.
// Areas are pixel counts for 2D masks, or any non-negative weight per element (face areas in mm²
// for meshes).
#pragma once

#include <cstdint>
#include <span>

namespace jointdq {

struct ConfusionArea {
  double tp = 0.0;  // predicted damage that is damage
  double fp = 0.0;  // predicted damage that is not
  double fn = 0.0;  // damage that was missed
  double tn = 0.0;

  ConfusionArea& operator+=(const ConfusionArea& o) {
    tp += o.tp, fp += o.fp, fn += o.fn, tn += o.tn;
    return *this;
  }
};

struct MaskScores {
  // With no true damage (GT = 0), recall and error are undefined and set to NaN; IoU and F1 are
  // 1 when nothing was predicted either, and 0 otherwise.
  double recall = 0.0;     // TP / GT
  double error = 0.0;      // FP / GT
  double precision = 0.0;  // TP / (TP + FP); NaN if nothing was predicted
  double iou = 0.0;        // TP / (TP + FP + FN)
  double f1 = 0.0;         // 2 TP / (2 TP + FP + FN)
};

// Compares two masks of equal size element by element; non-zero means damage.
// Throws InputError if the sizes differ.
[[nodiscard]] ConfusionArea CompareMasks(std::span<const std::uint8_t> predicted,
                                         std::span<const std::uint8_t> truth);

// The same, with a weight (area) per element.
[[nodiscard]] ConfusionArea CompareMasks(std::span<const std::uint8_t> predicted,
                                         std::span<const std::uint8_t> truth,
                                         std::span<const double> area);

[[nodiscard]] MaskScores Score(const ConfusionArea& c);

}  // namespace jointdq
