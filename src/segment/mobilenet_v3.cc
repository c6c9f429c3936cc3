#include "segment/mobilenet_v3.h"

#include <torch/nn/functional.h>

namespace jointdq::segment {
namespace F = torch::nn::functional;

namespace {

// Blocks whose outputs are the encoder's stride-2, 4, 8, 16 and 32 features.
constexpr int kFeatureBlocks[] = {0, 2, 5, 11, 14};

// 1/6 as the source graph saves it (a float16 constant): hard-swish and the gates multiply by
// this, not by 1/6 exactly, and the imported network reproduces the source's outputs only with it.
constexpr double kSixth = 0.1666259765625;

torch::Tensor HardSwish(const torch::Tensor& x) {
  return x * kSixth * torch::clamp(x + 3.0, 0.0, 6.0);
}

// TensorFlow "SAME": the output has ceil(in / stride) pixels, and an odd total padding puts the
// extra pixel at the bottom (right).
std::pair<int64_t, int64_t> SamePadding(int64_t in, int kernel, int stride) {
  const int64_t out = (in + stride - 1) / stride;
  const int64_t total = std::max<int64_t>((out - 1) * stride + kernel - in, 0);
  return {total / 2, total - total / 2};
}

}  // namespace

const std::vector<V3BlockSpec>& MobileNetV3LargeBlocks() {
  // TF-slim's V3_LARGE at depth multiplier 0.75 (channels rounded to multiples of 8), as the
  // CenterNet model's weights have them.
  static const std::vector<V3BlockSpec> blocks = {
      {16, 16, 3, 1, 0, false},    {64, 24, 3, 2, 0, false},    {72, 24, 3, 1, 0, false},
      {72, 32, 5, 2, 24, false},   {96, 32, 5, 1, 24, false},   {96, 32, 5, 1, 24, false},
      {192, 64, 3, 2, 0, true},    {160, 64, 3, 1, 0, true},    {144, 64, 3, 1, 0, true},
      {144, 64, 3, 1, 0, true},    {384, 88, 3, 1, 96, true},   {528, 88, 3, 1, 136, true},
      {528, 120, 5, 2, 136, true}, {720, 120, 5, 1, 184, true}, {720, 120, 5, 1, 184, true}};
  return blocks;
}

FoldedConvImpl::FoldedConvImpl(int in, int out, int kernel, int stride, bool depthwise,
                               V3Activation act)
    : kernel_(kernel), stride_(stride), act_(act) {
  conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, kernel)
                                                       .stride(stride)
                                                       .padding(0)
                                                       .groups(depthwise ? in : 1)
                                                       .bias(true)));
}

torch::Tensor FoldedConvImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = x;
  if (kernel_ > 1) {
    const auto [top, bottom] = SamePadding(x.size(2), kernel_, stride_);
    const auto [left, right] = SamePadding(x.size(3), kernel_, stride_);
    y = F::pad(y, F::PadFuncOptions({left, right, top, bottom}));
  }
  y = conv(y);
  switch (act_) {
    case V3Activation::kRelu:
      return torch::relu(y);
    case V3Activation::kHardSwish:
      return HardSwish(y);
    case V3Activation::kNone:
      break;
  }
  return y;
}

SqueezeExciteImpl::SqueezeExciteImpl(int channels, int squeezed) {
  reduce = register_module(
      "reduce", torch::nn::Conv2d(torch::nn::Conv2dOptions(channels, squeezed, 1).bias(true)));
  expand = register_module(
      "expand", torch::nn::Conv2d(torch::nn::Conv2dOptions(squeezed, channels, 1).bias(true)));
}

torch::Tensor SqueezeExciteImpl::forward(const torch::Tensor& x) {
  torch::Tensor s = x.mean({2, 3}, /*keepdim=*/true);
  s = expand(torch::relu(reduce(s)));
  return x * (torch::clamp(s + 3.0, 0.0, 6.0) * kSixth);
}

V3BlockImpl::V3BlockImpl(int in, int hidden, int out, int kernel, int stride, int se_channels,
                         V3Activation act)
    : residual_(stride == 1 && in == out) {
  if (hidden != in) {
    expand = register_module("expand", FoldedConv(in, hidden, 1, 1, false, act));
  }
  depthwise = register_module("depthwise", FoldedConv(hidden, hidden, kernel, stride, true, act));
  if (se_channels > 0) se = register_module("se", SqueezeExcite(hidden, se_channels));
  project = register_module("project", FoldedConv(hidden, out, 1, 1, false, V3Activation::kNone));
}

torch::Tensor V3BlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = expand.is_empty() ? x : expand(x);
  y = depthwise(y);
  if (!se.is_empty()) y = se(y);
  y = project(y);
  return residual_ ? x + y : y;
}

MobileNetV3EncoderImpl::MobileNetV3EncoderImpl() {
  stem = register_module("stem", FoldedConv(3, 16, 3, 2, false, V3Activation::kHardSwish));
  blocks = torch::nn::ModuleList();
  int in = 16;
  for (const V3BlockSpec& b : MobileNetV3LargeBlocks()) {
    blocks->push_back(V3Block(in, b.hidden, b.out, b.kernel, b.stride, b.se,
                              b.hard_swish ? V3Activation::kHardSwish : V3Activation::kRelu));
    in = b.out;
  }
  register_module("blocks", blocks);
}

void MobileNetV3EncoderImpl::ForwardPixels(const torch::Tensor& rgb255,
                                           std::vector<torch::Tensor>* features) {
  torch::Tensor y = stem(rgb255);
  size_t next = 0;
  for (size_t b = 0; b < blocks->size(); ++b) {
    y = blocks[b]->as<V3Block>()->forward(y);
    if (next < std::size(kFeatureBlocks) && static_cast<int>(b) == kFeatureBlocks[next]) {
      features->push_back(y);
      ++next;
    }
  }
}

std::vector<torch::Tensor> MobileNetV3EncoderImpl::forward(const torch::Tensor& x) {
  std::vector<torch::Tensor> features;
  ForwardPixels((x * 0.25 + 0.5) * 255.0, &features);
  return features;
}

}  // namespace jointdq::segment
