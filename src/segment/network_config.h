// The segmenter's architecture, as chosen on the command line and stored in model files.
#pragma once

#include <string>

namespace jointdq::segment {

struct NetworkConfig {
  std::string encoder = "resnet18";  // resnet18 | resnet34 | resnet50 | resnet101
  int base_width = 32;               // channels of the first ResNet stage (64 = torchvision)
  int fpn_channels = 64;             // channels of every pyramid level
  // Throws InputError for an unknown encoder or widths out of range.
  void Check() const;
};

}  // namespace jointdq::segment
