// `jointdq evaluate-2d`: predicted damage masks against ground truth, per image and on average
// (the paper's Table 1: mean recall and mean error per image), plus IoU and F1.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "metrics/mask_metrics.h"

namespace jointdq::segment {

struct ImageScore {
  std::string name;      // image stem
  ConfusionArea pixels;  // pixel counts
  MaskScores scores;
};

struct Evaluation2d {
  std::vector<ImageScore> images;
  // Means over images; recall and error over the images that have ground-truth damage.
  double mean_recall = 0, mean_error = 0, mean_iou = 0, mean_f1 = 0;
  size_t images_with_damage = 0;
  MaskScores pooled;  // all pixels of all images together
};

// `pred`: a folder of mask PNGs, or a `jointdq segment` output (its masks/ folder).
// `truth`: a folder of mask PNGs, a `jointdq synth` output (masks/), or annotations (VIA/COCO JSON
// or anything ReadAnnotatedImages takes). Images are matched by file stem; every prediction needs
// ground truth and sizes must agree.
[[nodiscard]] Evaluation2d Evaluate2d(const std::filesystem::path& pred,
                                      const std::filesystem::path& truth);

[[nodiscard]] nlohmann::json ToJson(const Evaluation2d& e);
[[nodiscard]] std::string FormatTable(const Evaluation2d& e);

}  // namespace jointdq::segment
