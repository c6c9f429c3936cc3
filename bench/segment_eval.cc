// Held-out evaluation of a segmentation model on synthetic joints it has never seen: renders
// `--frames` single frames per surface (sidewalk, parking, jpcp, random mixtures) at 1920x1080
// with seeds that training does not use, segments them, and prints the paper's Table 1 (mean
// recall and error per image) with IoU and F1, per surface and overall, plus inference time.
//
// Usage: segment_eval [--model PATH] [--frames N] [--seed S] [--threads T] [--out DIR]
//                     [--calibrate OUT_MODEL] [--threshold T] [--working-size PX]
//                     [--also-working-size PX]
//
// --threshold T scores at that probability threshold instead of the model's.
// --working-size runs the model at another inference size than its own (the longer side, px);
// --also-working-size PX (repeatable) averages the probabilities with those at further sizes
// (0: one pass, not the model's own further sizes).
//
// --calibrate first renders a calibration set (seeds from 800000, distinct from the held-out
// seeds, `--frames` per surface), picks the probability threshold with the best pooled F1
// (0.20 to 0.80 in steps of 0.05), writes the model with that threshold and the working sizes
// it was calibrated at to OUT_MODEL and then evaluates OUT_MODEL on the held-out frames.
// With --threshold T as well, the table is printed and OUT_MODEL gets T instead (a threshold
// chosen on other data, e.g. real photos; the model records both).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/allocator.h"
#include "core/atomic_file.h"
#include "metrics/mask_metrics.h"
#include "segment/model_file.h"
#include "segment/predictor.h"
#include "synth/synth.h"

namespace fs = std::filesystem;
using namespace jointdq;

namespace {

// Per-image means (the paper's Table 1) over the frames whose true damage covers at least
// kMinDamageFraction of the picture: FP/GT is meaningless when GT is a handful of pixels (one
// such frame dominated the mean at 6500 %). Frames with less (sound joints, a chip at the edge)
// are scored by their false positives as a share of the picture. Pooled recall and error
// (all pixels of all frames) are printed beside the means.
constexpr double kMinDamageFraction = 0.0005;  // 0.05 %: about 1000 px of a 1920x1080 frame

struct Tally {
  double recall = 0, error = 0, iou = 0, f1 = 0, sound_fp = 0;
  double tp = 0, fp = 0, fn = 0;
  int images = 0, scored = 0, sound = 0;
  void Add(const ConfusionArea& c, double pixels) {
    tp += c.tp;
    fp += c.fp;
    fn += c.fn;
    ++images;
    if (c.tp + c.fn >= kMinDamageFraction * pixels) {
      const MaskScores s = Score(c);
      recall += s.recall;
      error += s.error;
      iou += s.iou;
      f1 += s.f1;
      ++scored;
    } else {
      sound_fp += c.fp / pixels;
      ++sound;
    }
  }
  double PooledRecall() const { return tp + fn > 0 ? tp / (tp + fn) : NAN; }
  double PooledError() const { return tp + fn > 0 ? fp / (tp + fn) : NAN; }
  nlohmann::json Json() const {
    return {{"images", images},
            {"images_scored", scored},
            {"min_damage_fraction", kMinDamageFraction},
            {"mean_recall", scored ? recall / scored : NAN},
            {"mean_error", scored ? error / scored : NAN},
            {"mean_iou", scored ? iou / scored : NAN},
            {"mean_f1", scored ? f1 / scored : NAN},
            {"pooled_recall", PooledRecall()},
            {"pooled_error", PooledError()},
            {"images_little_damage", sound},
            {"little_damage_mean_fp_fraction", sound ? sound_fp / sound : NAN}};
  }
  void Print(const char* name) const {
    std::printf("%-10s %6d %6d %8.1f%% %8.1f%% %7.3f %7.3f %8.1f%% %8.1f%% %5d %8.3f%%\n", name,
                images, scored, scored ? 100 * recall / scored : NAN,
                scored ? 100 * error / scored : NAN, scored ? iou / scored : NAN,
                scored ? f1 / scored : NAN, 100 * PooledRecall(), 100 * PooledError(), sound,
                sound ? 100 * sound_fp / sound : NAN);
  }
};

// Renders `frames` dataset frames per surface from `seed` into dir/<surface>.
std::vector<fs::path> RenderSet(const fs::path& dir, std::uint64_t seed, int frames, int threads) {
  std::vector<fs::path> sets;
  int k = 0;
  for (const char* surface : {"sidewalk", "parking", "jpcp", "random"}) {
    synth::SynthOptions o;
    o.out_dir = dir / surface;
    o.seed = seed + 1000 * k++;
    o.surface = synth::ParseSurfaceChoice(surface);
    o.dataset = frames;
    o.threads = threads;
    synth::RunSynth(o);
    sets.push_back(o.out_dir);
  }
  return sets;
}

// The threshold with the best pooled F1 on a calibration set, or `chosen` (> 0) when given;
// writes the model with it.
fs::path Calibrate(const fs::path& model, const fs::path& out_model, int frames, int threads,
                   const segment::PredictOptions& predict, const fs::path& dir, double chosen) {
  fs::create_directories(dir);
  const std::vector<fs::path> sets = RenderSet(dir, 800000, frames, threads);
  segment::DamagePredictor predictor = segment::DamagePredictor::FromFile(model, "cpu");
  predictor.set_options(predict);
  std::vector<double> thresholds;
  for (int t = 20; t <= 80; t += 5) thresholds.push_back(t / 100.0);
  std::vector<ConfusionArea> sums(thresholds.size());
  for (const fs::path& set : sets) {
    for (int f = 0; f < frames; ++f) {
      char name[16];
      std::snprintf(name, sizeof(name), "%04d.png", f);
      const cv::Mat image = cv::imread((set / "images" / name).string(), cv::IMREAD_COLOR);
      const cv::Mat truth = cv::imread((set / "masks" / name).string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat probability = predictor.Predict(image);
      for (size_t t = 0; t < thresholds.size(); ++t) {
        const cv::Mat pred = probability >= thresholds[t];
        const ConfusionArea c =
            CompareMasks(std::span<const std::uint8_t>(pred.data, pred.total()),
                         std::span<const std::uint8_t>(truth.data, truth.total()));
        sums[t].tp += c.tp;
        sums[t].fp += c.fp;
        sums[t].fn += c.fn;
      }
    }
  }
  size_t best = 0;
  std::printf(
      "calibration (%d frames per surface, seeds from 800000): threshold, pooled recall, "
      "pooled error, F1\n",
      frames);
  for (size_t t = 0; t < thresholds.size(); ++t) {
    const MaskScores sc = Score(sums[t]);
    std::printf("  %.2f  %6.1f%%  %6.1f%%  %.3f\n", thresholds[t], 100 * sc.recall, 100 * sc.error,
                sc.f1);
    if (sc.f1 > Score(sums[best]).f1) best = t;
  }
  const double threshold = chosen > 0 ? chosen : thresholds[best];
  segment::LoadedModel loaded = segment::LoadModel(model);
  loaded.info.probability_threshold = threshold;
  // Calibrated at other inference sizes: the written model runs at those sizes by default.
  const std::vector<int> sizes = predictor.WorkingSizes();
  loaded.info.working_size = sizes.front();
  loaded.info.also_working_sizes.assign(sizes.begin() + 1, sizes.end());
  loaded.info.training["calibrated_threshold"] = {
      {"threshold", threshold},
      {"criterion", chosen > 0 ? "given (--threshold)" : "best pooled F1"},
      {"best_pooled_f1_threshold", thresholds[best]},
      {"frames_per_surface", frames},
      {"seed", 800000}};
  segment::SaveModel(out_model, loaded.net, loaded.info);
  std::printf("threshold %.2f written to %s\n\n", threshold, out_model.string().c_str());
  return out_model;
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();  // as `jointdq segment` does, so the inference time is the same
  fs::path model = segment::DefaultModelPath();
  int frames = 8;
  std::uint64_t seed = 900000;
  int threads = 2;
  fs::path out = fs::temp_directory_path() / "jointdq_segment_eval";
  fs::path calibrated;
  double threshold = 0;  // 0: the model's
  segment::PredictOptions predict;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf(
          "usage: segment_eval [--model PATH] [--frames N] [--seed S] [--threads T] [--out DIR] "
          "[--calibrate OUT_MODEL] [--threshold T] [--working-size PX] [--also-working-size "
          "PX]...\n");
      return 0;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr, "segment_eval: every option takes a value (see --help)\n");
    return 2;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--model")) model = argv[i + 1];
    if (!std::strcmp(argv[i], "--calibrate")) calibrated = argv[i + 1];
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    if (!std::strcmp(argv[i], "--working-size")) predict.working_size = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threshold")) threshold = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--also-working-size")) {
      predict.also_sizes.push_back(std::atoi(argv[i + 1]));
    }
  }
  try {
    predict.Check();  // before any frame is rendered
    if (threshold != 0 && !(threshold > 0 && threshold < 1)) {
      throw std::runtime_error("--threshold must be between 0 and 1");
    }
    fs::create_directories(out);
    segment::SetThreads(threads);
    if (!calibrated.empty()) {
      model =
          Calibrate(model, calibrated, frames, threads, predict, out / "calibration", threshold);
    }
    segment::DamagePredictor predictor = segment::DamagePredictor::FromFile(model, "cpu");
    predictor.set_options(predict);
    if (threshold == 0) threshold = predictor.info().probability_threshold;
    std::string sizes;
    for (const int size : predictor.WorkingSizes()) {
      sizes += (sizes.empty() ? "" : " + ") + std::to_string(size);
    }
    std::printf(
        "model %s (working size %s px, threshold %.2f), %d held-out frames per surface at "
        "1920x1080, seeds from %llu\n\n",
        model.string().c_str(), sizes.c_str(), threshold, frames,
        static_cast<unsigned long long>(seed));
    std::printf("%-10s %6s %6s %9s %9s %7s %7s %9s %9s %5s %9s\n", "surface", "images", "scored",
                "recall", "error", "IoU", "F1", "pooled R", "pooled E", "other", "other FP");
    Tally all;
    nlohmann::json report;
    double predict_seconds = 0;
    int predicted = 0;
    for (const fs::path& set : RenderSet(out, seed, frames, threads)) {
      const std::string surface = set.filename().string();
      Tally tally;
      for (int f = 0; f < frames; ++f) {
        char name[16];
        std::snprintf(name, sizeof(name), "%04d.png", f);
        const cv::Mat image = cv::imread((set / "images" / name).string(), cv::IMREAD_COLOR);
        const cv::Mat truth = cv::imread((set / "masks" / name).string(), cv::IMREAD_GRAYSCALE);
        const auto t0 = std::chrono::steady_clock::now();
        const cv::Mat probability = predictor.Predict(image);
        predict_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++predicted;
        const cv::Mat pred = probability >= threshold;
        const ConfusionArea c =
            CompareMasks(std::span<const std::uint8_t>(pred.data, pred.total()),
                         std::span<const std::uint8_t>(truth.data, truth.total()));
        tally.Add(c, static_cast<double>(truth.total()));
        all.Add(c, static_cast<double>(truth.total()));
      }
      tally.Print(surface.c_str());
      report[surface] = tally.Json();
    }
    all.Print("all");
    report["all"] = all.Json();
    report["seconds_per_frame_inference"] = predict_seconds / predicted;
    report["model"] = model.string();
    std::printf("\ninference %.3f s per 1920x1080 frame (%d threads)\n",
                predict_seconds / predicted, threads);
    WriteTextFileAtomically(out / "segment_eval.json", report.dump(2) + "\n");
    std::printf("json: %s\n", (out / "segment_eval.json").string().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "segment_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
