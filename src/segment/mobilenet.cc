#include "segment/mobilenet.h"

#include <torch/nn/functional.h>

namespace jointdq::segment {
namespace F = torch::nn::functional;

namespace {

// (expansion t, channels c, repeats n, first stride s) of MobileNetV2's seven stages.
struct StageSpec {
  int t, c, n, s;
};
constexpr StageSpec kStages[] = {{1, 16, 1, 1}, {6, 24, 2, 2},  {6, 32, 3, 2}, {6, 64, 4, 2},
                                 {6, 96, 3, 1}, {6, 160, 3, 2}, {6, 320, 1, 1}};
// Blocks whose outputs are the encoder's stride-2, 4, 8 and 16 features.
constexpr int kFeatureBlocks[] = {0, 2, 5, 12};

}  // namespace

KerasConvBnImpl::KerasConvBnImpl(int in, int out, int kernel, int stride, bool depthwise,
                                 bool relu6)
    : kernel_(kernel), stride_(stride), relu6_(relu6) {
  conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, kernel)
                                                       .stride(stride)
                                                       .padding(0)
                                                       .groups(depthwise ? in : 1)
                                                       .bias(false)));
  bn = register_module("bn", torch::nn::BatchNorm2d(torch::nn::BatchNorm2dOptions(out).eps(1e-3)));
}

torch::Tensor KerasConvBnImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = x;
  if (kernel_ > 1) {
    // Keras: stride 1 is "same" (k / 2 on every side); stride 2 pads (0, 1) in each direction
    // for an even input, then convolves "valid".
    const int p = kernel_ / 2;
    y = stride_ == 1 ? F::pad(y, F::PadFuncOptions({p, p, p, p}))
                     : F::pad(y, F::PadFuncOptions({p - 1, p, p - 1, p}));
  }
  y = bn(conv(y));
  return relu6_ ? torch::clamp(y, 0.0, 6.0) : y;
}

InvertedResidualImpl::InvertedResidualImpl(int in, int out, int stride, int expansion)
    : residual_(stride == 1 && in == out) {
  const int hidden = in * expansion;
  if (expansion != 1) {
    expand = register_module("expand", KerasConvBn(in, hidden, 1, 1, false, true));
  }
  depthwise = register_module("depthwise", KerasConvBn(hidden, hidden, 3, stride, true, true));
  project = register_module("project", KerasConvBn(hidden, out, 1, 1, false, false));
}

torch::Tensor InvertedResidualImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = expand.is_empty() ? x : expand(x);
  y = project(depthwise(y));
  return residual_ ? x + y : y;
}

MobileNetV2EncoderImpl::MobileNetV2EncoderImpl() {
  stem = register_module("stem", KerasConvBn(3, 32, 3, 2, false, true));
  blocks = torch::nn::ModuleList();
  int in = 32;
  for (const StageSpec& s : kStages) {
    for (int i = 0; i < s.n; ++i) {
      blocks->push_back(InvertedResidual(in, s.c, i == 0 ? s.s : 1, s.t));
      in = s.c;
    }
  }
  register_module("blocks", blocks);
  last = register_module("last", KerasConvBn(320, 1280, 1, 1, false, true));
}

torch::Tensor MobileNetV2EncoderImpl::ForwardUnit(const torch::Tensor& rgb01,
                                                  std::vector<torch::Tensor>* features) {
  torch::Tensor y = stem(rgb01);
  size_t next = 0;
  for (size_t b = 0; b < blocks->size(); ++b) {
    y = blocks[b]->as<InvertedResidual>()->forward(y);
    if (next < std::size(kFeatureBlocks) && static_cast<int>(b) == kFeatureBlocks[next]) {
      if (features != nullptr) features->push_back(y);
      ++next;
    }
  }
  y = last(y);
  if (features != nullptr) features->push_back(y);
  return y;
}

std::vector<torch::Tensor> MobileNetV2EncoderImpl::forward(const torch::Tensor& x) {
  std::vector<torch::Tensor> features;
  ForwardUnit(x * 0.25 + 0.5, &features);
  return features;
}

}  // namespace jointdq::segment
