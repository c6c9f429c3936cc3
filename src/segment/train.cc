#include "segment/train.h"

#include <torch/nn/functional.h>
#include <torch/optim.h>
#include <torch/serialize.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/plot.hpp>
#include <random>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/bounded_json.h"
#include "core/error.h"
#include "core/progress.h"
#include "metrics/mask_metrics.h"
#include "segment/dataset.h"
#include "segment/images.h"
#include "segment/loss.h"
#include "segment/model_file.h"
#include "segment/predictor.h"
#include "segment/pretrained.h"

namespace jointdq::segment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

double DefaultLearningRate(const TrainOptions& o) {
  if (o.learning_rate > 0) return o.learning_rate;
  return o.optimizer == "sgd" ? 1e-2 : 2e-3;
}

// The paper's staged schedule: heads only (first 40 %), ResNet stage 4 and up (next 40 %),
// everything at lr / 10 (last 20 %). Other schedules train everything from the start.
int StageOf(const TrainOptions& o, int epoch) {
  if (o.schedule != "paper") return 3;
  if (epoch < std::lround(0.4 * o.epochs)) return 1;
  if (epoch < std::lround(0.8 * o.epochs)) return 2;
  return 3;
}

double LearningRateAt(const TrainOptions& o, int epoch, int step, int steps_per_epoch) {
  const double base = DefaultLearningRate(o);
  if (o.schedule == "paper") return StageOf(o, epoch) == 3 ? base / 10 : base;
  if (o.schedule == "constant") return base;
  const double t = (epoch + static_cast<double>(step) / steps_per_epoch) / o.epochs;
  const double warmup = 0.03;
  if (t < warmup) return base * (0.1 + 0.9 * t / warmup);
  return base *
         (0.02 + 0.98 * 0.5 * (1 + std::cos(3.14159265358979 * (t - warmup) / (1 - warmup))));
}

std::unique_ptr<torch::optim::Optimizer> MakeOptimizer(const TrainOptions& o, DamageSegmenter& net,
                                                       int stage) {
  std::vector<torch::Tensor> params;
  if (stage == 1) {
    params = net->HeadParameters();
  } else if (stage == 2) {
    params = net->Stage4UpParameters();
  } else {
    params = net->parameters();
  }
  const double lr = DefaultLearningRate(o);
  // With an encoder scale the encoder's parameters form a second group (SetLearningRate gives it
  // lr x scale before every step); otherwise one group, as checkpoints of earlier runs hold.
  std::vector<torch::Tensor> encoder_params;
  if (o.encoder_lr_scale != 1.0) {
    std::set<const void*> encoder;
    for (const auto& p : net->Encoder().parameters()) encoder.insert(p.unsafeGetTensorImpl());
    std::vector<torch::Tensor> rest;
    for (const auto& p : params) {
      (encoder.count(p.unsafeGetTensorImpl()) ? encoder_params : rest).push_back(p);
    }
    params = std::move(rest);
  }
  std::unique_ptr<torch::optim::Optimizer> opt;
  if (o.optimizer == "sgd") {
    opt = std::make_unique<torch::optim::SGD>(
        params, torch::optim::SGDOptions(lr).momentum(o.momentum).weight_decay(o.weight_decay));
  } else {
    opt = std::make_unique<torch::optim::AdamW>(
        params, torch::optim::AdamWOptions(lr).weight_decay(o.weight_decay));
  }
  if (o.encoder_lr_scale != 1.0) {
    opt->add_param_group(torch::optim::OptimizerParamGroup(encoder_params));
  }
  return opt;
}

// Group 0 (or the only group) at lr, group 1 (the encoder, MakeOptimizer) at lr x the scale.
void SetLearningRate(torch::optim::Optimizer& opt, double lr, double encoder_scale) {
  auto& groups = opt.param_groups();
  for (size_t g = 0; g < groups.size(); ++g) {
    groups[g].options().set_lr(g == 0 ? lr : lr * encoder_scale);
  }
}

struct Validation {
  double loss = 0, recall = 0, error = 0, iou = 0, f1 = 0;
};

Validation Validate(DamageSegmenter& net, const std::vector<SegmentationSample>& samples,
                    const TrainOptions& o, torch::Device device) {
  Validation v;
  if (samples.empty()) return v;
  net->eval();
  torch::NoGradGuard no_grad;
  int with_damage = 0;
  for (const SegmentationSample& s : samples) {
    torch::Tensor x = ToInputTensor({s.bgr}).to(device);
    torch::Tensor y = ToTargetTensor({s.mask}).to(device);
    torch::Tensor valid = torch::zeros_like(y);
    valid.narrow(2, 0, s.bgr.rows).narrow(3, 0, s.bgr.cols).fill_(1.0);
    torch::Tensor logits = net->forward(x);
    v.loss += DamageLoss(logits, y, valid, o).item<double>();
    torch::Tensor pred = (logits > 0)
                             .to(torch::kU8)
                             .to(torch::kCPU)[0][0]
                             .narrow(0, 0, s.bgr.rows)
                             .narrow(1, 0, s.bgr.cols)
                             .contiguous();
    cv::Mat truth = s.mask.isContinuous() ? s.mask : s.mask.clone();
    const ConfusionArea c =
        CompareMasks(std::span<const std::uint8_t>(pred.data_ptr<std::uint8_t>(), pred.numel()),
                     std::span<const std::uint8_t>(truth.data, truth.total()));
    const MaskScores m = Score(c);
    v.iou += m.iou;
    v.f1 += m.f1;
    if (c.tp + c.fn > 0) {
      v.recall += m.recall;
      v.error += m.error;
      ++with_damage;
    }
  }
  const double n = static_cast<double>(samples.size());
  v.loss /= n;
  v.iou /= n;
  v.f1 /= n;
  if (with_damage > 0) {
    v.recall /= with_damage;
    v.error /= with_damage;
  }
  net->train();
  return v;
}

std::string HistoryCsv(const std::vector<EpochRecord>& history) {
  std::ostringstream s;
  s << "epoch,train_loss,val_loss,val_recall,val_error,val_iou,val_f1,learning_rate,seconds\n";
  for (const EpochRecord& e : history) {
    s << e.epoch << ',' << e.train_loss << ',' << e.val_loss << ',' << e.val_recall << ','
      << e.val_error << ',' << e.val_iou << ',' << e.val_f1 << ',' << e.learning_rate << ','
      << e.seconds << '\n';
  }
  return s.str();
}

json HistoryJson(const std::vector<EpochRecord>& history) {
  json j = json::array();
  for (const EpochRecord& e : history) {
    j.push_back({{"epoch", e.epoch},
                 {"train_loss", e.train_loss},
                 {"val_loss", e.val_loss},
                 {"val_recall", e.val_recall},
                 {"val_error", e.val_error},
                 {"val_iou", e.val_iou},
                 {"val_f1", e.val_f1},
                 {"learning_rate", e.learning_rate},
                 {"seconds", e.seconds}});
  }
  return j;
}

std::vector<EpochRecord> HistoryFromJson(const json& j) {
  std::vector<EpochRecord> h;
  for (const json& e : j) {
    EpochRecord r;
    r.epoch = e.at("epoch");
    r.train_loss = e.at("train_loss");
    r.val_loss = e.at("val_loss");
    r.val_recall = e.at("val_recall");
    r.val_error = e.at("val_error");
    r.val_iou = e.at("val_iou");
    r.val_f1 = e.at("val_f1");
    r.learning_rate = e.at("learning_rate");
    r.seconds = e.at("seconds");
    h.push_back(r);
  }
  return h;
}

// Training curves (the paper's Fig. 4): four panels drawn with OpenCV's plot module.
cv::Mat CurvesImage(const std::vector<EpochRecord>& history) {
  const int w = 480, h = 300;
  cv::Mat canvas(2 * h, 2 * w, CV_8UC3, cv::Scalar(255, 255, 255));
  struct Panel {
    const char* title;
    double EpochRecord::*field;
    cv::Scalar color;
  };
  const Panel panels[] = {{"training loss", &EpochRecord::train_loss, {200, 80, 0}},
                          {"validation loss", &EpochRecord::val_loss, {0, 120, 255}},
                          {"validation recall", &EpochRecord::val_recall, {0, 160, 0}},
                          {"validation error (FP / GT)", &EpochRecord::val_error, {0, 0, 200}}};
  for (int k = 0; k < 4; ++k) {
    cv::Mat x(1, static_cast<int>(history.size()), CV_64F),
        y(1, static_cast<int>(history.size()), CV_64F);
    double y_max = 0;
    for (size_t i = 0; i < history.size(); ++i) {
      x.at<double>(0, static_cast<int>(i)) = history[i].epoch;
      y.at<double>(0, static_cast<int>(i)) = history[i].*(panels[k].field);
      y_max = std::max(y_max, history[i].*(panels[k].field));
    }
    cv::Mat panel(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
    if (history.size() >= 2) {
      cv::Ptr<cv::plot::Plot2d> plot = cv::plot::Plot2d::create(x, y);
      plot->setPlotSize(w, h);
      plot->setMinY(0);
      plot->setMaxY(std::max(1e-6, y_max * 1.1));
      plot->setMinX(history.front().epoch);
      plot->setMaxX(history.back().epoch);
      plot->setPlotBackgroundColor(cv::Scalar(255, 255, 255));
      plot->setPlotAxisColor(cv::Scalar(90, 90, 90));
      plot->setPlotGridColor(cv::Scalar(225, 225, 225));
      plot->setPlotTextColor(cv::Scalar(60, 60, 60));
      plot->setPlotLineColor(panels[k].color);
      plot->setPlotLineWidth(2);
      plot->setInvertOrientation(true);
      plot->setShowText(false);
      plot->render(panel);
      if (panel.size() != cv::Size(w, h)) cv::resize(panel, panel, cv::Size(w, h));
    }
    char label[96];
    std::snprintf(label, sizeof(label), "%s (max %.3g) vs epoch", panels[k].title, y_max);
    cv::putText(panel, label, {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    panel.copyTo(canvas(cv::Rect((k % 2) * w, (k / 2) * h, w, h)));
  }
  return canvas;
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> buf;
  cv::imencode(".png", image, buf);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  });
}

// checkpoint/ is replaced as a whole: written to checkpoint.tmp/, then renamed.
void SaveCheckpoint(const TrainOptions& o, DamageSegmenter& net, torch::optim::Optimizer& opt,
                    const ModelInfo& info, int epochs_done, int stage, double best_f1,
                    const std::vector<EpochRecord>& history) {
  const fs::path& out_dir = o.out_dir;
  const fs::path tmp = out_dir / "checkpoint.tmp";
  const fs::path dir = out_dir / "checkpoint";
  const fs::path old = out_dir / "checkpoint.old";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  SaveModel(tmp / "model.pt", net, info);
  torch::serialize::OutputArchive archive;
  opt.save(archive);
  archive.save_to((tmp / "optimizer.pt").string());
  const json state = {{"epochs_done", epochs_done},
                      {"stage", stage},
                      {"best_f1", best_f1},
                      {"encoder_lr_scale", o.encoder_lr_scale},
                      {"history", HistoryJson(history)}};
  WriteTextFileAtomically(tmp / "state.json", state.dump(2));
  fs::remove_all(old);
  if (fs::exists(dir)) fs::rename(dir, old);
  fs::rename(tmp, dir);
  fs::remove_all(old);
}

// Where training starts: new weights (or a pretrained encoder), a whole model file, or where a
// checkpoint left off.
struct TrainStart {
  int epoch = 0;
  double best_f1 = -1;
  std::vector<EpochRecord> history;
  json state;  // checkpoint/state.json when resuming
};

// Loads the starting weights into `net` and records their origin in `info`.
TrainStart LoadStartingWeights(const TrainOptions& o, DamageSegmenter& net, ModelInfo& info) {
  TrainStart start;
  const fs::path checkpoint = o.out_dir / "checkpoint";
  if (o.resume) {
    if (!fs::is_regular_file(checkpoint / "state.json")) {
      throw FileError(checkpoint,
                      "nothing to resume: no checkpoint/state.json in the output folder");
    }
    LoadWeightsInto(checkpoint / "model.pt", net);
    std::ifstream in(checkpoint / "state.json");
    BoundedJson state = ParseBoundedJson(in);
    if (!state.ok()) throw FileError(checkpoint / "state.json", state.error);
    start.state = std::move(state.value);
    // The optimiser state holds one parameter group per learning rate (MakeOptimizer); a
    // checkpoint without the key predates the option and has one.
    const double scale = start.state.value("encoder_lr_scale", 1.0);
    if (scale != o.encoder_lr_scale) {
      char message[128];
      std::snprintf(message, sizeof(message),
                    "the checkpoint was trained with --encoder-lr-scale %g: resume with the same "
                    "value",
                    scale);
      throw InputError(message);
    }
    start.epoch = JsonInteger(start.state.at("epochs_done"));
    start.best_f1 = start.state.value("best_f1", -1.0);
    start.history = HistoryFromJson(start.state.at("history"));
    info.pretrained = ReadModelInfo(checkpoint / "model.pt").pretrained;
  } else if (!o.init_from.empty()) {
    LoadWeightsInto(o.init_from, net);
    info.pretrained = ReadModelInfo(o.init_from).pretrained;
  } else if (!o.pretrained.empty()) {
    info.pretrained = LoadPretrainedEncoder(o.pretrained, net).value("origin", json::object());
  }
  return start;
}

// The optimizer's state from the checkpoint, when it was saved in the stage training resumes
// in (a new stage trains other parameters with a new optimizer).
void RestoreOptimizer(const TrainOptions& o, const json& state, int stage, torch::Device device,
                      torch::optim::Optimizer& opt) {
  const fs::path file = o.out_dir / "checkpoint" / "optimizer.pt";
  if (state.value("stage", 3) != stage || !fs::is_regular_file(file)) return;
  torch::serialize::InputArchive archive;
  archive.load_from(file.string(), device);
  opt.load(archive);
}

// Draws the training image of each crop: uniformly, or with --source-weights a source by its
// weight, then one of its images.
class ImageSampler {
 public:
  ImageSampler(const TrainOptions& o, const SegmentationDataset& data)
      : num_images_(data.train.size()), by_source_(o.data.size()) {
    for (size_t i = 0; i < data.train.size(); ++i) by_source_[data.train[i].source].push_back(i);
    if (o.source_weights.empty()) return;
    double sum = 0;
    for (size_t k = 0; k < o.data.size(); ++k) {
      if (o.source_weights[k] > 0 && by_source_[k].empty()) {
        throw FileError(o.data[k],
                        "has no image in the training split but a weight in "
                        "--source-weights");
      }
      sum += o.source_weights[k];
      source_cdf_.push_back(sum);
    }
    for (double& c : source_cdf_) c /= sum;
  }

  size_t Draw(std::mt19937_64& rng) const {
    if (source_cdf_.empty()) return rng() % num_images_;
    const double u = static_cast<double>(rng() >> 11) / 9007199254740992.0;
    size_t k = 0;
    while (k + 1 < source_cdf_.size() && (u >= source_cdf_[k] || by_source_[k].empty())) ++k;
    return by_source_[k][rng() % by_source_[k].size()];
  }

 private:
  size_t num_images_;
  std::vector<std::vector<size_t>> by_source_;  // indices into data.train per data source
  std::vector<double> source_cdf_;              // empty: uniform over all images
};

// What every epoch of one training run shares.
struct TrainContext {
  const TrainOptions& o;
  const SegmentationDataset& data;
  const ImageSampler& sampler;
  torch::Device device;
  int steps;  // per epoch
};

// The training steps of one epoch: the record's epoch, mean training loss and last learning
// rate. Throws TrainingDiverged when a step's loss is NaN or explodes against the first
// epoch's mean (first_epoch_loss; -1 during the first epoch).
EpochRecord TrainSteps(const TrainContext& c, DamageSegmenter& net, torch::optim::Optimizer& opt,
                       std::mt19937_64& order_rng, int epoch, double first_epoch_loss,
                       Progress& progress) {
  const TrainOptions& o = c.o;
  double loss_sum = 0;
  double lr = 0;
  for (int step = 0; step < c.steps; ++step) {
    lr = LearningRateAt(o, epoch, step, c.steps);
    SetLearningRate(opt, lr, o.encoder_lr_scale);
    std::vector<cv::Mat> images, masks;
    for (int b = 0; b < o.batch_size; ++b) {
      const size_t index = c.sampler.Draw(order_rng);
      const std::uint64_t seed =
          o.seed * 1000003ULL + (static_cast<std::uint64_t>(epoch) * c.steps + step) * 131ULL + b;
      AugmentedSample s =
          Augment(c.data.train[index].bgr, c.data.train[index].mask, o.augment, seed);
      images.push_back(std::move(s.bgr));
      masks.push_back(std::move(s.mask));
    }
    torch::Tensor x = ToInputTensor(images).to(c.device);
    torch::Tensor y = ToTargetTensor(masks).to(c.device);
    torch::Tensor valid = torch::ones_like(y);
    opt.zero_grad();
    torch::Tensor loss = DamageLoss(net->forward(x), y, valid, o);
    const double value = loss.item<double>();
    if (!std::isfinite(value) || (first_epoch_loss > 0 && value > 50 * first_epoch_loss + 10)) {
      throw TrainingDiverged("training diverged at epoch " + std::to_string(epoch + 1) + ", step " +
                             std::to_string(step + 1) + ": the loss is " + std::to_string(value) +
                             "; lower --lr (now " + std::to_string(lr) +
                             ") and continue with --resume from the last checkpoint");
    }
    loss.backward();
    opt.step();
    loss_sum += value;
    char detail[64];
    std::snprintf(detail, sizeof(detail), "loss %.4f", loss_sum / (step + 1));
    progress.Update(step + 1, detail);
  }
  EpochRecord record;
  record.epoch = epoch + 1;
  record.train_loss = loss_sum / c.steps;
  record.learning_rate = lr;
  return record;
}

void AddValidation(const Validation& v, EpochRecord& record) {
  record.val_loss = v.loss;
  record.val_recall = v.recall;
  record.val_error = v.error;
  record.val_iou = v.iou;
  record.val_f1 = v.f1;
}

std::string EpochSummary(const EpochRecord& r) {
  char summary[160];
  std::snprintf(summary, sizeof(summary),
                "loss %.4f | val loss %.4f recall %.1f%% error %.1f%% IoU %.3f", r.train_loss,
                r.val_loss, 100 * r.val_recall, 100 * r.val_error, r.val_iou);
  return summary;
}

// After each epoch: model.pt when the epoch is the best so far (validation F1, or without a
// validation split the lowest training loss), then the checkpoint, history.csv and curves.png.
void SaveEpoch(const TrainContext& c, DamageSegmenter& net, torch::optim::Optimizer& opt, int stage,
               const std::vector<EpochRecord>& history, const fs::path& best_model, ModelInfo& info,
               double& best_f1) {
  const EpochRecord& record = history.back();
  info.training = {{"epochs", record.epoch},
                   {"train_images", c.data.train.size()},
                   {"validation_images", c.data.validation.size()},
                   {"last_epoch", HistoryJson({record})[0]}};
  const double score = c.data.validation.empty() ? -record.train_loss : record.val_f1;
  if (score > best_f1) {
    best_f1 = score;
    SaveModel(best_model, net, info);
  }
  SaveCheckpoint(c.o, net, opt, info, record.epoch, stage, best_f1, history);
  WriteTextFileAtomically(c.o.out_dir / "history.csv", HistoryCsv(history));
  WritePng(c.o.out_dir / "curves.png", CurvesImage(history));
}

}  // namespace

void TrainOptions::Check() const {
  network.Check();
  augment.Check();
  if (data.empty()) throw InputError("give at least one training data source");
  if (out_dir.empty()) throw InputError("--out is required");
  if (working_size < 64 || working_size > 8192)
    throw InputError("--working-size must be 64 to 8192");
  if (epochs < 1) throw InputError("--epochs must be at least 1");
  if (batch_size < 1) throw InputError("--batch must be at least 1");
  if (steps_per_epoch < 0) throw InputError("--steps must be 0 or more");
  if (optimizer != "adamw" && optimizer != "sgd")
    throw InputError("--optimizer must be adamw or sgd");
  if (schedule != "cosine" && schedule != "constant" && schedule != "paper") {
    throw InputError("--schedule must be cosine, constant or paper");
  }
  if (learning_rate < 0 || !std::isfinite(learning_rate)) throw InputError("--lr must be positive");
  if (weight_decay < 0) throw InputError("--weight-decay must be 0 or more");
  if (!(encoder_lr_scale > 0 && encoder_lr_scale <= 1)) {
    throw InputError("--encoder-lr-scale must be above 0 and at most 1");
  }
  if (val_fraction < 0 || val_fraction >= 1) throw InputError("--val-fraction must be in [0, 1)");
  if (threads < 0) throw InputError("--threads must be 0 (all cores) or more");
  if (positive_weight <= 0) throw InputError("--positive-weight must be positive");
  if (dice_over != "batch" && dice_over != "crop") throw InputError("--dice must be batch or crop");
  if (!(focal_gamma >= 0 && focal_gamma <= 5)) {
    throw InputError("--focal-gamma must be between 0 (plain BCE) and 5");
  }
  if (max_hours < 0) throw InputError("--max-hours must be 0 or more");
  if (!init_from.empty() && !resume && !fs::is_regular_file(init_from))
    throw FileError(init_from, "--init-from: no such model file");
  if (!pretrained.empty()) {
    if (!init_from.empty()) {
      throw InputError(
          "--pretrained starts the encoder of a new model; --init-from starts a whole "
          "model: give one of them");
    }
    if (!resume && !fs::is_regular_file(pretrained))
      throw FileError(pretrained,
                      "--pretrained: no such encoder file (run jointdq import-weights)");
  }
  if (!source_weights.empty()) {
    if (source_weights.size() != data.size()) {
      throw InputError("--source-weights has " + std::to_string(source_weights.size()) +
                       " weights for " + std::to_string(data.size()) + " data sources");
    }
    double sum = 0;
    for (double w : source_weights) {
      if (!(w >= 0) || !std::isfinite(w)) throw InputError("--source-weights must be 0 or more");
      sum += w;
    }
    if (!(sum > 0)) throw InputError("--source-weights: at least one weight must be positive");
  }
}

TrainResult Train(const TrainOptions& o) {
  o.Check();
  SetThreads(o.threads);
  const torch::Device device = ResolveDevice(o.device);
  torch::manual_seed(o.seed);
  ModelInfo info;
  info.network = o.network;
  info.working_size = o.working_size;
  DamageSegmenter net(o.network);
  TrainStart start = LoadStartingWeights(o, net, info);
  // The folder once the weights are in: a model file that does not fit leaves nothing behind.
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw FileError(o.out_dir, "cannot create the output folder: " + ec.message());
  // The data after the weights: a wrong model file is refused before minutes of image loading.
  const SegmentationDataset data =
      LoadSegmentationDataset(o.data, o.working_size, o.val_fraction, o.seed);
  if (data.train.empty()) throw InputError("the training split is empty: add images");
  const ImageSampler sampler(o, data);
  net->to(device);
  net->train();
  int stage = StageOf(o, start.epoch);
  std::unique_ptr<torch::optim::Optimizer> opt = MakeOptimizer(o, net, stage);
  if (o.resume) RestoreOptimizer(o, start.state, stage, device, *opt);

  const int steps = o.steps_per_epoch > 0
                        ? o.steps_per_epoch
                        : std::max<int>(1, static_cast<int>(data.train.size()) / o.batch_size);
  const TrainContext context{o, data, sampler, device, steps};
  const auto t_start = std::chrono::steady_clock::now();
  TrainResult result;
  result.best_model = o.out_dir / "model.pt";
  std::mt19937_64 order_rng(o.seed * 7919 + start.epoch);
  std::vector<EpochRecord>& history = start.history;
  double best_f1 = start.best_f1;
  double first_epoch_loss = history.empty() ? -1 : history.front().train_loss;

  for (int epoch = start.epoch; epoch < o.epochs; ++epoch) {
    if (StageOf(o, epoch) != stage) {
      stage = StageOf(o, epoch);
      opt = MakeOptimizer(o, net, stage);
    }
    const auto t_epoch = std::chrono::steady_clock::now();
    Progress progress("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(o.epochs), steps);
    EpochRecord record =
        TrainSteps(context, net, *opt, order_rng, epoch, first_epoch_loss, progress);
    if (first_epoch_loss < 0) first_epoch_loss = record.train_loss;
    AddValidation(Validate(net, data.validation, o, device), record);
    record.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_epoch).count();
    history.push_back(record);
    progress.Finish(EpochSummary(record));
    SaveEpoch(context, net, *opt, stage, history, result.best_model, info, best_f1);
    const double hours =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() / 3600;
    if (o.max_hours > 0 && hours >= o.max_hours && epoch + 1 < o.epochs) {
      result.stopped_early = true;
      break;
    }
  }
  result.history = history;
  return result;
}

}  // namespace jointdq::segment
