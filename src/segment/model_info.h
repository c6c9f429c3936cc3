// The description a model file carries beside its weights ("jointdq_meta"): the architecture,
// the input convention, the threshold and the provenance. Plain JSON, no libtorch, so the
// description's parser builds and is fuzzed without the segmentation stage (fuzz/).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "segment/network_config.h"

namespace jointdq::segment {

struct ModelInfo {
  NetworkConfig network;
  int working_size = 768;              // input images are resized so their longer side is this (px)
  double probability_threshold = 0.5;  // damage when p >= this
  // Further working sizes (px) whose probabilities are averaged with the working size's: the
  // multi-scale prediction the threshold was calibrated with (empty: one pass).
  std::vector<int> also_working_sizes;
  nlohmann::json training;  // provenance: data, epochs, metrics (free-form)
  // Where the encoder's starting weights came from (package, version, licence; null when trained
  // from scratch): the attribution the weights' licence asks for, kept through fine-tuning.
  nlohmann::json pretrained;
};

[[nodiscard]] nlohmann::json ToJson(const ModelInfo& info);
[[nodiscard]] ModelInfo ModelInfoFromJson(const nlohmann::json& j,
                                          const std::filesystem::path& source);

// The description as the model file stores it (JSON text). Throws FileError naming `source` when
// the text is not JSON, not a jointdq model description, or describes a network out of range.
[[nodiscard]] ModelInfo ModelInfoFromDescription(std::string_view text,
                                                 const std::filesystem::path& source);

}  // namespace jointdq::segment
