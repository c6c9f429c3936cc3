#include "segment/loss.h"

#include <gtest/gtest.h>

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
