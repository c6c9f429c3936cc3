// Rendering speed of jointdq synth: one 1920x1080 frame of a default sweep (all cores), the
// scene build it renders from, and a training set (`synth --dataset`) written on one thread and
// on two (its samples render side by side).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "synth/renderer.h"
#include "synth/synth.h"

namespace {

using namespace jointdq::synth;

const SweepSetup& Setup() {
  static const SweepSetup setup = [] {
    SynthOptions o;
    o.out_dir = "unused";
    // Seed 3 with markers: a wet parking lot, the slowest of the seeds looked at.
    o.seed = 3;
    o.frames = 50;
    o.markers = true;
    return MakeSweep(o);
  }();
  return setup;
}

void BM_RenderFrame1080p(benchmark::State& state) {
  const SweepSetup& s = Setup();
  size_t k = 0;
  for (auto _ : state) {
    RenderedFrame f = Render(s.scene, s.intrinsics, s.poses[k++ % s.poses.size()]);
    benchmark::DoNotOptimize(f.rgb.data());
  }
  state.SetLabel("1920x1080");
}
BENCHMARK(BM_RenderFrame1080p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

void BM_RenderAndCameraEffects1080p(benchmark::State& state) {
  const SweepSetup& s = Setup();
  size_t k = 0;
  for (auto _ : state) {
    const size_t i = k++ % s.poses.size();
    RenderedFrame f = Render(s.scene, s.intrinsics, s.poses[i]);
    auto rgb = ApplyCameraEffects(f, s.effects[i]);
    benchmark::DoNotOptimize(rgb.data());
  }
}
BENCHMARK(BM_RenderAndCameraEffects1080p)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);

void BM_BuildSweepScene(benchmark::State& state) {
  for (auto _ : state) {
    SynthOptions o;
    o.out_dir = "unused";
    o.seed = 1;
    SweepSetup s = MakeSweep(o);
    benchmark::DoNotOptimize(s.scene.lit.data());
  }
}
BENCHMARK(BM_BuildSweepScene)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// Six 1920x1080 training frames written to disk, as `jointdq synth --dataset 6 --threads N`.
void BM_Dataset1080p(benchmark::State& state) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() /
                                    ("jointdq_synth_bench_" + std::to_string(::getpid()));
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    SynthOptions o;
    o.out_dir = out;
    o.seed = 5000;
    o.dataset = 6;
    o.threads = static_cast<int>(state.range(0));
    RunSynth(o);
  }
  std::filesystem::remove_all(out);
  state.SetLabel("6 frames, " + std::to_string(state.range(0)) + " thread(s)");
}
BENCHMARK(BM_Dataset1080p)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
