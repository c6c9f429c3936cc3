// The training loss of the damage segmenter: BCE with extra weight on damage pixels (damage is a
// few percent of the pixels) plus soft Dice, over the whole batch or per damaged crop.
#pragma once

#include <torch/torch.h>

#include "segment/train.h"

namespace jointdq::segment {

// logits, target (0/1) and valid (1 inside the image, 0 on padding): [batch, 1, H, W]. Uses
// options.positive_weight, dice_weight and dice_over.
[[nodiscard]] torch::Tensor DamageLoss(const torch::Tensor& logits, const torch::Tensor& target,
                                       const torch::Tensor& valid, const TrainOptions& options);

}  // namespace jointdq::segment
