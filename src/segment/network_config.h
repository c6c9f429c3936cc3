// The segmenter's architecture, as chosen on the command line and stored in model files.
#pragma once

#include <string>

namespace jointdq::segment {

struct NetworkConfig {
  // resnet18 | resnet34 | resnet50 | resnet101 (widths set by base_width) | mobilenetv2 (width
  // 1.0, the layout of the pretrained ImageNet weights jointdq imports) | mobilenetv3 (Large,
  // width 0.75, the layout of the COCO-trained detector's backbone); base_width is for ResNets
  std::string encoder = "resnet18";
  int base_width = 32;    // channels of the first ResNet stage (64 = torchvision)
  int fpn_channels = 64;  // channels of every pyramid level
  // Resolution of the damage logits before the final resize: 4 = the Panoptic FPN head alone
  // (logits at 1/4 of the working size); 2 = plus a refinement decoder that brings the stem's
  // stride-2 features in, for sharper spall outlines.
  int head_stride = 2;
  // Throws InputError for an unknown encoder or widths out of range.
  void Check() const;
  [[nodiscard]] bool IsResNet() const { return encoder.rfind("resnet", 0) == 0; }
};

}  // namespace jointdq::segment
