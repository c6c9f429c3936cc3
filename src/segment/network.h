// The damage segmentation network: a ResNet or MobileNetV2 (segment/mobilenet.h) encoder with a
// feature pyramid (FPN) decoder and a pixel-wise damage head (semantic segmentation, one logit per
// pixel).
//
// Parameter names are the checkpoint format: "encoder.stem.conv.weight",
// "encoder.layer3.1.conv2.weight", "fpn.lateral2.weight", "head.out.bias", ... A test pins them.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "segment/mobilenet.h"
#include "segment/mobilenet_v3.h"
#include "segment/network_config.h"

namespace jointdq::segment {

class ConvBnReluImpl : public torch::nn::Module {
 public:
  ConvBnReluImpl(int in, int out, int kernel, int stride, bool relu = true);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
  bool relu_;
};
TORCH_MODULE(ConvBnRelu);

class ResidualBlockImpl : public torch::nn::Module {
 public:
  // Basic block (two 3x3) when bottleneck is false, else 1x1-3x3-1x1 with expansion 4.
  ResidualBlockImpl(int in, int width, int stride, bool bottleneck);
  torch::Tensor forward(const torch::Tensor& x);
  int out_channels() const { return out_channels_; }

 private:
  torch::nn::Sequential body{nullptr};
  torch::nn::Sequential shortcut{nullptr};  // empty when the identity fits
  int out_channels_;
};
TORCH_MODULE(ResidualBlock);

class ResNetEncoderImpl : public torch::nn::Module {
 public:
  explicit ResNetEncoderImpl(const NetworkConfig& config);
  // Feature maps at strides 2 (the stem), 4, 8, 16, 32.
  std::vector<torch::Tensor> forward(const torch::Tensor& x);
  std::vector<int> out_channels() const { return out_channels_; }

 private:
  ConvBnRelu stem{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
  std::vector<int> out_channels_;
};
TORCH_MODULE(ResNetEncoder);

// Feature pyramid (Lin et al. 2017): 1x1 laterals, top-down nearest upsampling, 3x3 smoothing.
class FpnDecoderImpl : public torch::nn::Module {
 public:
  FpnDecoderImpl(const std::vector<int>& in_channels, int channels);
  // Strides 4..32 in, strides 4..32 out, each with `channels` channels.
  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& features);

 private:
  std::vector<torch::nn::Conv2d> lateral_;
  std::vector<ConvBnRelu> smooth_;
};
TORCH_MODULE(FpnDecoder);

// Semantic head (as in Panoptic FPN): every level to stride 4, summed, one logit per pixel.
// Without logits it returns the fused stride-4 features (channels / 2) for a RefineDecoder.
class DamageHeadImpl : public torch::nn::Module {
 public:
  DamageHeadImpl(int channels, bool logits);
  torch::Tensor forward(const std::vector<torch::Tensor>& pyramid);  // stride 4

 private:
  std::vector<ConvBnRelu> level_;
  ConvBnRelu fuse{nullptr};
  torch::nn::Conv2d out{nullptr};
};
TORCH_MODULE(DamageHead);

// Brings the stride-4 head features to stride 2 with the stem's features (a U-Net-style skip).
// Spall outlines are ragged and the sawcut groove between two spalls is only a few pixels wide:
// stride-4 logits blur both. (A further full-resolution stage tripled the training time on a
// CPU for little gain.)
class RefineDecoderImpl : public torch::nn::Module {
 public:
  RefineDecoderImpl(int head_channels, int stem_channels);
  torch::Tensor forward(const torch::Tensor& head_features,
                        const torch::Tensor& stem_features);  // logits at stride 2

 private:
  ConvBnRelu stem_lateral{nullptr}, half{nullptr};
  torch::nn::Conv2d out{nullptr};
};
TORCH_MODULE(RefineDecoder);

class DamageSegmenterImpl : public torch::nn::Module {
 public:
  explicit DamageSegmenterImpl(const NetworkConfig& config);
  // x: N x 3 x H x W normalised RGB (H, W multiples of 32). Returns N x 1 x H x W logits.
  torch::Tensor forward(const torch::Tensor& x);
  const NetworkConfig& config() const { return config_; }

  // The encoder module, registered as "encoder" (ResNet, MobileNetV2 or V3): pretrained weights
  // load into it (segment/pretrained.h).
  torch::nn::Module& Encoder();

  // Parameter groups for the paper's staged schedule (heads; encoder stage 4 and up, i.e. the
  // stride-16 and stride-32 stages; all).
  std::vector<torch::Tensor> HeadParameters();
  std::vector<torch::Tensor> Stage4UpParameters();

 private:
  NetworkConfig config_;
  ResNetEncoder encoder{nullptr};            // a ResNet encoder, or
  MobileNetV2Encoder mobilenet{nullptr};     // MobileNetV2, registered under the same name, or
  MobileNetV3Encoder mobilenet_v3{nullptr};  // MobileNetV3, the same
  FpnDecoder fpn{nullptr};
  DamageHead head{nullptr};
  RefineDecoder refine{nullptr};  // when head_stride is 2
};
TORCH_MODULE(DamageSegmenter);

}  // namespace jointdq::segment
