#include "segment/network.h"

#include <torch/nn/functional.h>
#include <torch/nn/modules/pooling.h>

#include "core/error.h"

namespace jointdq::segment {
namespace F = torch::nn::functional;

ConvBnReluImpl::ConvBnReluImpl(int in, int out, int kernel, int stride, bool relu) : relu_(relu) {
  conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, kernel)
                                                       .stride(stride)
                                                       .padding(kernel / 2)
                                                       .bias(false)));
  bn = register_module("bn", torch::nn::BatchNorm2d(out));
}

torch::Tensor ConvBnReluImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = bn(conv(x));
  return relu_ ? torch::relu(y) : y;
}

ResidualBlockImpl::ResidualBlockImpl(int in, int width, int stride, bool bottleneck) {
  body = torch::nn::Sequential();
  if (bottleneck) {
    out_channels_ = width * 4;
    body->push_back(ConvBnRelu(in, width, 1, 1));
    body->push_back(ConvBnRelu(width, width, 3, stride));
    body->push_back(ConvBnRelu(width, out_channels_, 1, 1, /*relu=*/false));
  } else {
    out_channels_ = width;
    body->push_back(ConvBnRelu(in, width, 3, stride));
    body->push_back(ConvBnRelu(width, width, 3, 1, /*relu=*/false));
  }
  register_module("body", body);
  shortcut = torch::nn::Sequential();
  if (stride != 1 || in != out_channels_) {
    shortcut->push_back(ConvBnRelu(in, out_channels_, 1, stride, /*relu=*/false));
  }
  register_module("shortcut", shortcut);
}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor identity = shortcut->is_empty() ? x : shortcut->forward(x);
  return torch::relu(body->forward(x) + identity);
}

ResNetEncoderImpl::ResNetEncoderImpl(const NetworkConfig& config) {
  config.Check();
  std::vector<int> blocks;
  bool bottleneck = false;
  if (config.encoder == "resnet18") {
    blocks = {2, 2, 2, 2};
  } else if (config.encoder == "resnet34") {
    blocks = {3, 4, 6, 3};
  } else if (config.encoder == "resnet50") {
    blocks = {3, 4, 6, 3};
    bottleneck = true;
  } else {
    blocks = {3, 4, 23, 3};
    bottleneck = true;
  }
  const int w = config.base_width;
  stem = register_module("stem", ConvBnRelu(3, w, 7, 2));
  out_channels_.push_back(w);
  int in = w;
  torch::nn::Sequential* layers[4] = {&layer1, &layer2, &layer3, &layer4};
  for (int stage = 0; stage < 4; ++stage) {
    torch::nn::Sequential layer;
    const int width = w << stage;
    for (int b = 0; b < blocks[stage]; ++b) {
      const int stride = (b == 0 && stage > 0) ? 2 : 1;
      ResidualBlock block(in, width, stride, bottleneck);
      in = block->out_channels();
      layer->push_back(block);
    }
    *layers[stage] = register_module("layer" + std::to_string(stage + 1), layer);
    out_channels_.push_back(in);
  }
}

std::vector<torch::Tensor> ResNetEncoderImpl::forward(const torch::Tensor& x) {
  torch::Tensor c1 = stem(x);
  torch::Tensor c2 =
      layer1->forward(F::max_pool2d(c1, F::MaxPool2dFuncOptions(3).stride(2).padding(1)));
  torch::Tensor c3 = layer2->forward(c2);
  torch::Tensor c4 = layer3->forward(c3);
  torch::Tensor c5 = layer4->forward(c4);
  return {c1, c2, c3, c4, c5};
}

FpnDecoderImpl::FpnDecoderImpl(const std::vector<int>& in_channels, int channels) {
  for (size_t i = 0; i < in_channels.size(); ++i) {
    const std::string level = std::to_string(i + 2);
    lateral_.push_back(
        register_module("lateral" + level,
                        torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels[i], channels, 1))));
    smooth_.push_back(register_module("smooth" + level, ConvBnRelu(channels, channels, 3, 1)));
  }
}

std::vector<torch::Tensor> FpnDecoderImpl::forward(const std::vector<torch::Tensor>& features) {
  std::vector<torch::Tensor> out(features.size());
  torch::Tensor top;
  for (size_t k = features.size(); k-- > 0;) {
    torch::Tensor lat = lateral_[k]->forward(features[k]);
    if (top.defined()) {
      lat = lat + F::interpolate(top, F::InterpolateFuncOptions()
                                          .size(std::vector<int64_t>{lat.size(2), lat.size(3)})
                                          .mode(torch::kNearest));
    }
    top = lat;
    out[k] = smooth_[k]->forward(lat);
  }
  return out;
}

DamageHeadImpl::DamageHeadImpl(int channels, bool logits) {
  const int half = channels / 2;
  for (int i = 0; i < 4; ++i) {
    level_.push_back(
        register_module("level" + std::to_string(i + 2), ConvBnRelu(channels, half, 3, 1)));
  }
  fuse = register_module("fuse", ConvBnRelu(half, half, 3, 1));
  if (logits) out = register_module("out", torch::nn::Conv2d(torch::nn::Conv2dOptions(half, 1, 1)));
}

torch::Tensor DamageHeadImpl::forward(const std::vector<torch::Tensor>& pyramid) {
  const std::vector<int64_t> size = {pyramid[0].size(2), pyramid[0].size(3)};
  torch::Tensor sum;
  for (size_t i = 0; i < pyramid.size(); ++i) {
    torch::Tensor y = level_[i]->forward(pyramid[i]);
    if (i > 0) {
      y = F::interpolate(
          y, F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(false));
    }
    sum = sum.defined() ? sum + y : y;
  }
  torch::Tensor features = fuse(sum);
  return out.is_empty() ? features : out(features);
}

RefineDecoderImpl::RefineDecoderImpl(int head_channels, int stem_channels) {
  const int mid = std::max(8, head_channels / 2);
  stem_lateral = register_module("stem_lateral", ConvBnRelu(stem_channels, mid, 1, 1));
  half = register_module("half", ConvBnRelu(head_channels + mid, mid, 3, 1));
  out = register_module("out", torch::nn::Conv2d(torch::nn::Conv2dOptions(mid, 1, 1)));
}

torch::Tensor RefineDecoderImpl::forward(const torch::Tensor& head_features,
                                         const torch::Tensor& stem_features) {
  torch::Tensor s2 = stem_lateral(stem_features);
  torch::Tensor up =
      F::interpolate(head_features, F::InterpolateFuncOptions()
                                        .size(std::vector<int64_t>{s2.size(2), s2.size(3)})
                                        .mode(torch::kNearest));
  return out(half(torch::cat({up, s2}, 1)));
}

DamageSegmenterImpl::DamageSegmenterImpl(const NetworkConfig& config) : config_(config) {
  config_.Check();
  std::vector<int> channels;
  if (config_.IsResNet()) {
    encoder = register_module("encoder", ResNetEncoder(config_));
    channels = encoder->out_channels();
  } else if (config_.encoder == "mobilenetv3") {
    mobilenet_v3 = register_module("encoder", MobileNetV3Encoder());
    channels = mobilenet_v3->out_channels();
  } else {
    mobilenet = register_module("encoder", MobileNetV2Encoder());
    channels = mobilenet->out_channels();
  }
  fpn = register_module("fpn", FpnDecoder(std::vector<int>(channels.begin() + 1, channels.end()),
                                          config_.fpn_channels));
  const bool refined = config_.head_stride == 2;
  head = register_module("head", DamageHead(config_.fpn_channels, /*logits=*/!refined));
  if (refined) {
    refine = register_module("refine", RefineDecoder(config_.fpn_channels / 2, channels[0]));
  }
}

torch::Tensor DamageSegmenterImpl::forward(const torch::Tensor& x_nchw) {
  // The activations channels-last (NHWC): the CPU's convolutions then take oneDNN's kernels,
  // about a third faster than NCHW for a training step and a fifth for inference on 2 cores,
  // with the same result to float rounding (docs/segment.md, "Channels-last activations").
  const torch::Tensor x = x_nchw.contiguous(torch::MemoryFormat::ChannelsLast);
  std::vector<torch::Tensor> features = !encoder.is_empty()     ? encoder(x)
                                        : !mobilenet.is_empty() ? mobilenet(x)
                                                                : mobilenet_v3(x);
  const torch::Tensor c1 = features.front();
  features.erase(features.begin());
  torch::Tensor logits = head(fpn(features));
  if (!refine.is_empty()) logits = refine(logits, c1);
  return F::interpolate(logits, F::InterpolateFuncOptions()
                                    .size(std::vector<int64_t>{x.size(2), x.size(3)})
                                    .mode(torch::kBilinear)
                                    .align_corners(false));
}

torch::nn::Module& DamageSegmenterImpl::Encoder() {
  if (!encoder.is_empty()) return *encoder;
  if (!mobilenet.is_empty()) return *mobilenet;
  return *mobilenet_v3;
}

std::vector<torch::Tensor> DamageSegmenterImpl::HeadParameters() {
  std::vector<torch::Tensor> p = fpn->parameters();
  for (const auto& t : head->parameters()) p.push_back(t);
  if (!refine.is_empty()) {
    for (const auto& t : refine->parameters()) p.push_back(t);
  }
  return p;
}

std::vector<torch::Tensor> DamageSegmenterImpl::Stage4UpParameters() {
  std::vector<torch::Tensor> p = HeadParameters();
  const int first_stride16_block = mobilenet_v3.is_empty()
                                       ? MobileNetV2EncoderImpl::kFirstStride16Block
                                       : MobileNetV3EncoderImpl::kFirstStride16Block;
  for (const auto& item : Encoder().named_parameters()) {
    const std::string& name = item.key();
    bool upper = name.rfind("layer3.", 0) == 0 || name.rfind("layer4.", 0) == 0 ||
                 name.rfind("last.", 0) == 0;
    if (name.rfind("blocks.", 0) == 0) {
      upper = std::stoi(name.substr(7)) >= first_stride16_block;
    }
    if (upper) p.push_back(item.value());
  }
  return p;
}

}  // namespace jointdq::segment
