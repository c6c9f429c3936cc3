// Rendering speed of jointdq synth: one 1920x1080 frame of a default sweep (all cores), and
// the scene build it renders from.
#include <benchmark/benchmark.h>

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

}  // namespace

BENCHMARK_MAIN();
