// MobileNetV2 (Sandler et al. 2018, width 1.0) as an encoder for the damage segmenter, laid out
// exactly as Keras builds it (keras.applications.MobileNetV2), so weights trained there load
// one-to-one (segment/pretrained.h): 3x3 stride-2 convolutions pad one pixel at the bottom
// and right only ("correct_pad"), batch normalisation has epsilon 1e-3, activations are ReLU6,
// and the input is RGB in [0, 1] (the convention of the ImageNet weights jointdq imports).
//
// Module names, the checkpoint format: "stem.conv.weight", "blocks.3.expand.bn.running_mean",
// "blocks.0.depthwise.conv.weight", "blocks.16.project.bn.bias", "last.conv.weight".
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include <vector>

namespace jointdq::segment {

// Convolution (no bias) + batch norm (epsilon 1e-3) + optional ReLU6, padded as Keras pads it.
class KerasConvBnImpl : public torch::nn::Module {
 public:
  KerasConvBnImpl(int in, int out, int kernel, int stride, bool depthwise, bool relu6);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
  int kernel_, stride_;
  bool relu6_;
};
TORCH_MODULE(KerasConvBn);

// Inverted residual: 1x1 expansion (absent in block 0), 3x3 depthwise, 1x1 linear projection,
// plus the input when the stride is 1 and the channels agree.
class InvertedResidualImpl : public torch::nn::Module {
 public:
  InvertedResidualImpl(int in, int out, int stride, int expansion);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  KerasConvBn expand{nullptr}, depthwise{nullptr}, project{nullptr};
  bool residual_;
};
TORCH_MODULE(InvertedResidual);

class MobileNetV2EncoderImpl : public torch::nn::Module {
 public:
  MobileNetV2EncoderImpl();
  // x: jointdq's normalised input ((v / 255 - 0.5) / 0.25, images/ToInputTensor), converted to
  // [0, 1] inside. Feature maps at strides 2, 4, 8, 16, 32 (16, 24, 32, 96, 1280 channels).
  std::vector<torch::Tensor> forward(const torch::Tensor& x);
  std::vector<int> out_channels() const { return {16, 24, 32, 96, 1280}; }
  // The same network on an input already in [0, 1] (the source model's convention), returning
  // the last feature map only: what the import's exactness test compares.
  torch::Tensor ForwardUnit(const torch::Tensor& rgb01, std::vector<torch::Tensor>* features);
  // Index of the first block at stride 16: blocks from here on (and `last`) are "stage 4 and
  // up" in the paper's staged schedule.
  static constexpr int kFirstStride16Block = 6;

 private:
  KerasConvBn stem{nullptr};
  torch::nn::ModuleList blocks{nullptr};
  KerasConvBn last{nullptr};
};
TORCH_MODULE(MobileNetV2Encoder);

}  // namespace jointdq::segment
