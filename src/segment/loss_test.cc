#include "segment/loss.h"

#include <gtest/gtest.h>

#include <cmath>

namespace jointdq::segment {
namespace {

// Logits that give probability ~1 inside `predicted` and ~0 elsewhere.
torch::Tensor LogitsOf(const torch::Tensor& predicted) { return (predicted * 2 - 1) * 20; }

TEST(DamageLoss, PerCropDiceWeighsASmallMissedSpallLikeALargeOne) {
  // Crop 0: a 16x16 spall, found. Crop 1: a 2x2 spall, missed.
  torch::Tensor target = torch::zeros({2, 1, 32, 32});
  target.index_put_({0, 0, torch::indexing::Slice(8, 24), torch::indexing::Slice(8, 24)}, 1.0);
  target.index_put_({1, 0, torch::indexing::Slice(4, 6), torch::indexing::Slice(4, 6)}, 1.0);
  torch::Tensor predicted = target.clone();
  predicted.index_put_({1}, 0.0);
  const torch::Tensor valid = torch::ones_like(target);
  TrainOptions batch, crop;
  batch.dice_weight = crop.dice_weight = 1.0;
  batch.positive_weight = crop.positive_weight = 1.0;
  batch.dice_over = "batch";
  crop.dice_over = "crop";
  const double over_batch = DamageLoss(LogitsOf(predicted), target, valid, batch).item<double>();
  const double over_crops = DamageLoss(LogitsOf(predicted), target, valid, crop).item<double>();
  // Over the batch the missed 4 pixels are 4 of 260: Dice loss ~0.015. Per crop: (0 + 0.8) / 2.
  EXPECT_LT(over_batch, 0.1);
  EXPECT_GT(over_crops, 0.35);
  // Everything found: both near zero.
  EXPECT_LT(DamageLoss(LogitsOf(target), target, valid, crop).item<double>(), 0.01);
}

TEST(DamageLoss, PerCropDiceLeavesCropsWithoutDamageToTheBce) {
  torch::Tensor target = torch::zeros({2, 1, 32, 32});
  target.index_put_({0, 0, torch::indexing::Slice(8, 24), torch::indexing::Slice(8, 24)}, 1.0);
  TrainOptions crop;
  crop.dice_over = "crop";
  crop.positive_weight = 1.0;
  const torch::Tensor valid = torch::ones_like(target);
  // One false pixel in the crop without damage: only its BCE share (~20 / 2048) is added.
  torch::Tensor predicted = target.clone();
  predicted.index_put_({1, 0, 30, 30}, 1.0);
  const double clean = DamageLoss(LogitsOf(target), target, valid, crop).item<double>();
  const double one_false = DamageLoss(LogitsOf(predicted), target, valid, crop).item<double>();
  EXPECT_GT(one_false, clean);
  EXPECT_LT(one_false - clean, 0.02);
  // A batch without any damage has no Dice term at all.
  const torch::Tensor none = torch::zeros({1, 1, 32, 32});
  EXPECT_LT(DamageLoss(LogitsOf(none), none, torch::ones_like(none), crop).item<double>(), 1e-6);
}

TEST(DamageLoss, FocalBceWeighsHardPixelsOverEasyOnes) {
  torch::Tensor target = torch::zeros({1, 1, 16, 16});
  target.index_put_({0, 0, torch::indexing::Slice(4, 8), torch::indexing::Slice(4, 8)}, 1.0);
  const torch::Tensor valid = torch::ones_like(target);
  // Every pixel right at p_true = 0.95 (easy); then one damage pixel at p_true = 0.1 (hard).
  const torch::Tensor easy = (target * 2 - 1) * std::log(0.95 / 0.05);
  torch::Tensor hard = easy.clone();
  hard.index_put_({0, 0, 5, 5}, std::log(0.1 / 0.9));
  TrainOptions plain, focal;
  plain.dice_weight = focal.dice_weight = 0.0;
  plain.positive_weight = focal.positive_weight = 1.0;
  focal.focal_gamma = 2.0;
  auto loss = [&](const torch::Tensor& logits, const TrainOptions& o) {
    return DamageLoss(logits, target, valid, o).item<double>();
  };
  // Easy pixels: (1 - 0.95)^2 = 0.0025 of their plain BCE.
  EXPECT_NEAR(loss(easy, focal) / loss(easy, plain), 0.0025, 1e-4);
  // The one hard pixel's share: 0.81 of its plain BCE (log 10 / 256 per pixel), so it makes up
  // most of the focal loss but a small part of the plain one.
  const double hard_plain = loss(hard, plain) - loss(easy, plain) * 255.0 / 256.0;
  const double hard_focal = loss(hard, focal) - loss(easy, focal) * 255.0 / 256.0;
  EXPECT_NEAR(hard_focal / hard_plain, 0.81, 0.01);
  EXPECT_GT(hard_focal / loss(hard, focal), 0.5);
  EXPECT_LT(hard_plain / loss(hard, plain), 0.2);
  // The gradient still flows through the BCE (the modulation itself is held fixed).
  torch::Tensor logits = hard.clone().requires_grad_(true);
  DamageLoss(logits, target, valid, focal).backward();
  EXPECT_LT(logits.grad()[0][0][5][5].item<double>(), 0.0);  // raise the missed pixel
}

TEST(DamageLoss, PaddingDoesNotCount) {
  torch::Tensor target = torch::zeros({1, 1, 32, 32});
  target.index_put_({0, 0, torch::indexing::Slice(8, 24), torch::indexing::Slice(8, 24)}, 1.0);
  torch::Tensor valid = torch::ones_like(target);
  valid.index_put_({0, 0, torch::indexing::Slice(), torch::indexing::Slice(28, 32)}, 0.0);
  // False damage only on the padding.
  torch::Tensor predicted = target.clone();
  predicted.index_put_({0, 0, torch::indexing::Slice(), torch::indexing::Slice(28, 32)}, 1.0);
  for (const char* over : {"batch", "crop"}) {
    TrainOptions o;
    o.dice_over = over;
    EXPECT_LT(DamageLoss(LogitsOf(predicted), target, valid, o).item<double>(), 0.01) << over;
  }
}

}  // namespace
}  // namespace jointdq::segment
