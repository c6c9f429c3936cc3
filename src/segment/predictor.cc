#include "segment/predictor.h"

#include <torch/cuda.h>
#include <torch/utils.h>

#include <opencv2/imgproc.hpp>
#include <thread>

#include "core/error.h"
#include "segment/images.h"

namespace jointdq::segment {

torch::Device ResolveDevice(const std::string& name) {
  if (name == "cpu") return torch::kCPU;
  if (name == "cuda") {
    if (!torch::cuda::is_available()) {
      throw InputError("--device cuda: this jointdq build's libtorch has no usable CUDA device");
    }
    return torch::kCUDA;
  }
  if (name == "auto") return torch::cuda::is_available() ? torch::kCUDA : torch::kCPU;
  throw InputError("--device must be auto, cpu or cuda (got '" + name + "')");
}

void SetThreads(int threads) {
  if (threads < 0) throw InputError("--threads must be 0 (all cores) or more");
  const int n =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
}

void PredictOptions::Check() const {
  if (working_size != 0 && (working_size < 64 || working_size > 8192)) {
    throw InputError("--working-size must be 0 (the model's) or 64 to 8192 px (got " +
                     std::to_string(working_size) + ")");
  }
  if (also_sizes.size() == 1 && also_sizes[0] == 0) return;  // one pass, not the model's sizes
  for (const int size : also_sizes) {
    if (size < 64 || size > 8192) {
      throw InputError(
          "--also-working-size must be 64 to 8192 px, or a single 0 for one pass (got " +
          std::to_string(size) + ")");
    }
  }
}

void DamagePredictor::set_options(const PredictOptions& options) {
  options.Check();
  options_ = options;
}

DamagePredictor::DamagePredictor(DamageSegmenter net, ModelInfo info, torch::Device device)
    : net_(std::move(net)), info_(std::move(info)), device_(device) {
  net_->to(device_);
  net_->eval();
}

DamagePredictor DamagePredictor::FromFile(const std::filesystem::path& model,
                                          const std::string& device) {
  LoadedModel loaded = LoadModel(model);
  return DamagePredictor(loaded.net, loaded.info, ResolveDevice(device));
}

std::vector<cv::Mat> DamagePredictor::Predict(const std::vector<cv::Mat>& images) {
  if (images.empty()) return {};
  const cv::Size full = images.front().size();
  for (const cv::Mat& image : images) {
    if (image.size() != full) throw InputError("images in one batch must have one size");
  }
  const std::vector<int> sizes = WorkingSizes();
  std::vector<cv::Mat> out;
  for (const int size : sizes) {
    std::vector<cv::Mat> p = PredictAt(images, WorkingSize(full, size));
    if (out.empty()) {
      out = std::move(p);
    } else {
      for (size_t i = 0; i < out.size(); ++i) out[i] += p[i];
    }
  }
  if (sizes.size() > 1) {
    for (cv::Mat& m : out) m *= 1.0 / static_cast<double>(sizes.size());
  }
  return out;
}

std::vector<int> DamagePredictor::WorkingSizes() const {
  std::vector<int> sizes = {options_.working_size > 0 ? options_.working_size : info_.working_size};
  // The model's further sizes were calibrated with its own working size only.
  const bool model_sizes = options_.also_sizes.empty() && options_.working_size == 0;
  const std::vector<int>& also = model_sizes ? info_.also_working_sizes : options_.also_sizes;
  for (const int size : also) {
    if (size > 0) sizes.push_back(size);
  }
  return sizes;
}

std::vector<cv::Mat> DamagePredictor::PredictAt(const std::vector<cv::Mat>& images,
                                                const cv::Size& work) {
  const cv::Size full = images.front().size();
  std::vector<cv::Mat> resized(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    cv::resize(images[i], resized[i], work, 0, 0, cv::INTER_AREA);
  }
  torch::NoGradGuard no_grad;
  const torch::Tensor input = ToInputTensor(resized).to(device_);
  torch::Tensor prob = torch::sigmoid(net_->forward(input));
  if (options_.flip_average) {
    // The mirrored batch (its padding then lies left of the picture); its output mirrored back
    // lines up with the picture again.
    prob = 0.5 * (prob + torch::sigmoid(net_->forward(input.flip({3}))).flip({3}));
  }
  prob = prob.to(torch::kCPU).contiguous();
  std::vector<cv::Mat> out(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    torch::Tensor p = prob[static_cast<int64_t>(i)][0]
                          .narrow(0, 0, work.height)
                          .narrow(1, 0, work.width)
                          .contiguous();
    cv::Mat small(work, CV_32F, p.data_ptr<float>());
    cv::resize(small, out[i], full, 0, 0, cv::INTER_LINEAR);
  }
  return out;
}

}  // namespace jointdq::segment
