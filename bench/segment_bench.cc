// Segmentation speed on 1920x1080 frames with 2 threads (target: <= 0.5 s per frame on 2 cores).
// Uses the shipped model when present (else the default architecture with random weights; the
// speed is the same). Run: build/bench/segment_bench
// It keeps freed memory for reuse as `jointdq` does (core/allocator.h); `--default-allocator`
// measures with the C library's defaults instead, for comparison.
#include <benchmark/benchmark.h>

#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/allocator.h"
#include "segment/model_file.h"
#include "segment/predictor.h"
#include "segment/segment_images.h"

namespace {

using namespace jointdq::segment;

DamagePredictor MakePredictor() {
  SetThreads(2);
  const auto path = DefaultModelPath();
  if (std::filesystem::is_regular_file(path)) return DamagePredictor::FromFile(path, "cpu");
  ModelInfo info;
  return DamagePredictor(DamageSegmenter(info.network), info, torch::kCPU);
}

cv::Mat Frame() {
  cv::Mat frame(1080, 1920, CV_8UC3);
  cv::randu(frame, 60, 200);
  return frame;
}

// Network inference: resize to the working size, forward pass, probability back at 1920x1080.
void BM_PredictFrame1920x1080(benchmark::State& state) {
  DamagePredictor predictor = MakePredictor();
  const cv::Mat frame = Frame();
  (void)predictor.Predict(frame);  // warm-up
  for (auto _ : state) benchmark::DoNotOptimize(predictor.Predict(frame).data);
  state.counters["working_size"] = predictor.info().working_size;
}

// What `jointdq segment` does per frame: read the PNG, predict, write masks, colored and
// probability PNGs (model loading excluded, as it happens once per run).
void BM_SegmentCommandPerFrame(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / "jointdq_segment_bench";
  std::filesystem::create_directories(dir);
  const auto image = dir / "frame.png";
  cv::imwrite(image.string(), Frame());
  SegmentOptions options;
  options.out_dir = dir / "out";
  options.threads = 2;
  if (!std::filesystem::is_regular_file(DefaultModelPath())) {
    ModelInfo info;  // no shipped model: the default architecture with random weights
    DamageSegmenter net(info.network);
    SaveModel(dir / "random.pt", net, info);
    options.model = dir / "random.pt";
  }
  const int frames = 4;
  std::vector<std::filesystem::path> images(frames, image);
  for (int i = 1; i < frames; ++i) {
    images[i] = dir / ("frame" + std::to_string(i) + ".png");
    std::filesystem::copy_file(image, images[i], std::filesystem::copy_options::overwrite_existing);
  }
  for (auto _ : state) {
    const SegmentSummary s = SegmentImages(images, options);
    state.counters["s_per_frame"] = s.seconds_per_image;
  }
}

}  // namespace

BENCHMARK(BM_PredictFrame1920x1080)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_SegmentCommandPerFrame)->Unit(benchmark::kMillisecond)->Iterations(2);

int main(int argc, char** argv) {
  bool default_allocator = false;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--default-allocator")) {
      default_allocator = true;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  if (!default_allocator) jointdq::KeepFreedMemoryForReuse();
  benchmark::AddCustomContext("allocator", default_allocator ? "default" : "reuse freed memory");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
