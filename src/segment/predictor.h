// Damage probability for whole images with a trained segmenter: resize to the model's working
// resolution, run the network, map the probability back to full resolution.
#pragma once

#include <torch/types.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "segment/model_file.h"
#include "segment/predict_options.h"

namespace jointdq::segment {

// "auto" (CUDA when the linked libtorch has it, else CPU), "cpu" or "cuda".
[[nodiscard]] torch::Device ResolveDevice(const std::string& name);

// Sets libtorch's intra-op threads; 0 means every core.
void SetThreads(int threads);

class DamagePredictor {
 public:
  DamagePredictor(DamageSegmenter net, ModelInfo info, torch::Device device);
  [[nodiscard]] static DamagePredictor FromFile(const std::filesystem::path& model,
                                                const std::string& device = "auto");

  // Per-pixel damage probability (CV_32F in [0, 1]) for BGR images of one size.
  [[nodiscard]] std::vector<cv::Mat> Predict(const std::vector<cv::Mat>& bgr_images);
  [[nodiscard]] cv::Mat Predict(const cv::Mat& bgr) {
    return Predict(std::vector<cv::Mat>{bgr})[0];
  }

  const ModelInfo& info() const { return info_; }
  // Throws InputError when `options` fail their check.
  void set_options(const PredictOptions& options);
  const PredictOptions& options() const { return options_; }
  // The working sizes (px) each image is run at, the probabilities averaged: the working size
  // first, then the further sizes of the options or, by default, of the model.
  [[nodiscard]] std::vector<int> WorkingSizes() const;

 private:
  // One pass at one working size (px, WorkingSize's), probabilities at the images' size.
  std::vector<cv::Mat> PredictAt(const std::vector<cv::Mat>& bgr_images, const cv::Size& work);
  DamageSegmenter net_;
  ModelInfo info_;
  torch::Device device_;
  PredictOptions options_;
};

}  // namespace jointdq::segment
