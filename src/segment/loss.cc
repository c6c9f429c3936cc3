#include "segment/loss.h"

#include <torch/nn/functional.h>

namespace jointdq::segment {

torch::Tensor DamageLoss(const torch::Tensor& logits, const torch::Tensor& target,
                         const torch::Tensor& valid, const TrainOptions& o) {
  torch::Tensor weight = valid * (1.0 + (o.positive_weight - 1.0) * target);
  if (o.focal_gamma > 0) {
    // (1 - p_t)^gamma, not differentiated: it sets how much each pixel's BCE counts.
    const torch::Tensor p_true = torch::sigmoid(logits.detach()) * (2 * target - 1) + (1 - target);
    weight = weight * (1.0 - p_true).clamp_min(0.0).pow(o.focal_gamma);
  }
  const torch::Tensor bce =
      torch::nn::functional::binary_cross_entropy_with_logits(
          logits, target,
          torch::nn::functional::BinaryCrossEntropyWithLogitsFuncOptions().weight(weight).reduction(
              torch::kSum)) /
      valid.sum().clamp_min(1.0);
  const torch::Tensor p = torch::sigmoid(logits) * valid;
  if (o.dice_over == "crop") {
    // Crops without damage are left to the BCE: their Dice would be 1 for any false pixel.
    const torch::Tensor inter = (p * target).sum({1, 2, 3});
    const torch::Tensor truth = target.sum({1, 2, 3});
    const torch::Tensor dice = 1.0 - (2.0 * inter + 1.0) / (p.sum({1, 2, 3}) + truth + 1.0);
    const torch::Tensor damaged = (truth > 0).to(dice.dtype());
    return bce + o.dice_weight * (dice * damaged).sum() / damaged.sum().clamp_min(1.0);
  }
  const torch::Tensor inter = (p * target).sum();
  const torch::Tensor dice = 1.0 - (2.0 * inter + 1.0) / (p.sum() + target.sum() + 1.0);
  return bce + o.dice_weight * dice;
}

}  // namespace jointdq::segment
