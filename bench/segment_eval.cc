// Held-out evaluation of a segmentation model on synthetic joints it has never seen: renders
// `--frames` single frames per surface (sidewalk, parking, jpcp, random mixtures) at 1920x1080
// with seeds that training does not use, segments them, and prints the paper's Table 1 (mean
// recall and error per image) with IoU and F1, per surface and overall, plus inference time.
//
// Usage: segment_eval [--model PATH] [--frames N] [--seed S] [--threads T] [--out DIR]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/atomic_file.h"
#include "metrics/mask_metrics.h"
#include "segment/model_file.h"
#include "segment/predictor.h"
#include "synth/synth.h"

namespace fs = std::filesystem;
using namespace jointdq;

namespace {

struct Tally {
  double recall = 0, error = 0, iou = 0, f1 = 0;
  int images = 0, with_damage = 0;
  void Add(const ConfusionArea& c) {
    const MaskScores s = Score(c);
    iou += s.iou;
    f1 += s.f1;
    ++images;
    if (c.tp + c.fn > 0) {
      recall += s.recall;
      error += s.error;
      ++with_damage;
    }
  }
  nlohmann::json Json() const {
    return {{"images", images},
            {"images_with_damage", with_damage},
            {"mean_recall", with_damage ? recall / with_damage : NAN},
            {"mean_error", with_damage ? error / with_damage : NAN},
            {"mean_iou", iou / images},
            {"mean_f1", f1 / images}};
  }
  void Print(const char* name) const {
    std::printf("%-10s %6d %8.1f%% %8.1f%% %8.3f %8.3f\n", name, images,
                with_damage ? 100 * recall / with_damage : NAN,
                with_damage ? 100 * error / with_damage : NAN, iou / images, f1 / images);
  }
};

}  // namespace

int main(int argc, char** argv) {
  fs::path model = segment::DefaultModelPath();
  int frames = 8;
  std::uint64_t seed = 900000;
  int threads = 2;
  fs::path out = fs::temp_directory_path() / "jointdq_segment_eval";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--model")) model = argv[i + 1];
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
  }
  try {
    fs::create_directories(out);
    segment::SetThreads(threads);
    segment::DamagePredictor predictor = segment::DamagePredictor::FromFile(model, "cpu");
    std::printf("model %s, %d held-out frames per surface at 1920x1080, seeds from %llu\n\n",
                model.string().c_str(), frames, static_cast<unsigned long long>(seed));
    std::printf("%-10s %6s %9s %9s %8s %8s\n", "surface", "images", "recall", "error", "IoU", "F1");
    Tally all;
    nlohmann::json report;
    double predict_seconds = 0;
    int predicted = 0;
    int k = 0;
    for (const char* surface : {"sidewalk", "parking", "jpcp", "random"}) {
      synth::SynthOptions o;
      o.out_dir = out / surface;
      o.seed = seed + 1000 * k++;
      o.surface = surface;
      o.dataset = frames;
      o.threads = threads;
      synth::RunSynth(o);
      Tally tally;
      for (int f = 0; f < frames; ++f) {
        char name[16];
        std::snprintf(name, sizeof(name), "%04d.png", f);
        const cv::Mat image = cv::imread((o.out_dir / "images" / name).string(), cv::IMREAD_COLOR);
        const cv::Mat truth =
            cv::imread((o.out_dir / "masks" / name).string(), cv::IMREAD_GRAYSCALE);
        const auto t0 = std::chrono::steady_clock::now();
        const cv::Mat probability = predictor.Predict(image);
        predict_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++predicted;
        const cv::Mat pred = probability >= predictor.info().probability_threshold;
        const ConfusionArea c =
            CompareMasks(std::span<const std::uint8_t>(pred.data, pred.total()),
                         std::span<const std::uint8_t>(truth.data, truth.total()));
        tally.Add(c);
        all.Add(c);
      }
      tally.Print(surface);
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
