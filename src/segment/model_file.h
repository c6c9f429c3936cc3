// Model files: the network's parameters and buffers under their module names, plus a JSON
// description ("jointdq_meta", segment/model_info.h) of the architecture and the input
// convention, so a file alone says how to build and feed its network.
#pragma once

#include <filesystem>
#include <string>

#include "segment/model_info.h"
#include "segment/network.h"

namespace jointdq::segment {

// Writes `net` and `info` to `path` atomically.
void SaveModel(const std::filesystem::path& path, DamageSegmenter& net, const ModelInfo& info);

struct LoadedModel {
  DamageSegmenter net{nullptr};
  ModelInfo info;
};

// Builds the network the file describes and loads its weights. Throws InputError naming the file
// if it is missing, not a jointdq model, or its weights do not fit its architecture.
[[nodiscard]] LoadedModel LoadModel(const std::filesystem::path& path);

// Reads only the description of the model file at `path` (no weights). Throws InputError naming
// the file if it is missing or not a jointdq model.
[[nodiscard]] ModelInfo ReadModelInfo(const std::filesystem::path& path);

// Copies weights from `path` into `net` (transfer learning, --init-from). The architecture must
// match, or `path` is a resnet18 model and `net` a resnet34 one of the same widths (its extra
// blocks then start as identities, so `net` computes what the resnet18 model did); throws
// InputError naming the file and the first mismatching parameter otherwise.
void LoadWeightsInto(const std::filesystem::path& path, DamageSegmenter& net);

// Weight-space interpolation of two models of one architecture, typically a model and its own
// fine-tuning: every floating-point parameter and buffer of the result is
// (1 - weight_b) * a + weight_b * b, integer buffers are b's. Between a model trained on the
// renders and its fine-tuning on real photos, the blend keeps more of what the first learned
// than the fine-tuning does (docs/segment.md, "Weight averaging"). The description is b's, its
// provenance recording the blend. Throws InputError when weight_b lies outside [0, 1] and
// FileError naming a file when it cannot be read or the architectures differ.
[[nodiscard]] LoadedModel AverageModels(const std::filesystem::path& a,
                                        const std::filesystem::path& b, double weight_b);

// The model used when none is given: $JOINTDQ_MODEL, else the shipped model next to the
// installed binary or in the source tree (models/jointdq-damage.pt).
[[nodiscard]] std::filesystem::path DefaultModelPath();

}  // namespace jointdq::segment
