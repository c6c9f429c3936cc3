// Quantify throughput on a 2,000,000-face binary PLY (target: <= 2 s on one core, the paper 6 s).
// Run: build/bench/quantify_bench   (single-threaded code; the figure is per core)
#include <benchmark/benchmark.h>

#include <filesystem>

#include "io/mesh_io.h"
#include "io/ply_writer.h"
#include "quantify/quantify.h"
#include "testing/analytic_meshes.h"

namespace {

using jointdq::ColoredMesh;

// 1000 x 1000 cells = 2,000,000 triangles, 0.5 mm spacing, with a red patch and bright grey.
const std::filesystem::path& LargePly() {
  static const std::filesystem::path path = [] {
    auto p = std::filesystem::temp_directory_path() / "jointdq_bench_2m_faces.ply";
    ColoredMesh mesh =
        jointdq::testing::MakeGrid(1000, 1000, 0.5, {0.0, 0.0}, [](double x, double y) {
          if (x > 100 && x < 300 && y > 200 && y < 230) return jointdq::testing::kDamageRed;
          if (static_cast<int>(x * 7 + y * 13) % 17 == 0) return jointdq::testing::kBrightGrey;
          return jointdq::testing::kConcreteGrey;
        });
    jointdq::WritePly(p, mesh);
    return p;
  }();
  return path;
}

void BM_ReadPly2MFaces(benchmark::State& state) {
  const auto& path = LargePly();
  for (auto _ : state) {
    ColoredMesh mesh = jointdq::ReadMesh(path);
    benchmark::DoNotOptimize(mesh.triangles.data());
  }
  state.counters["faces"] = 2e6;
}

void BM_Quantify2MFaces(benchmark::State& state) {
  const ColoredMesh mesh = jointdq::ReadMesh(LargePly());
  jointdq::quantify::QuantifyOptions options;
  options.sweep_thresholds = {190, 210, 230, 250};
  for (auto _ : state) {
    auto result = jointdq::quantify::Quantify(mesh, options);
    benchmark::DoNotOptimize(result.damage_area_mm2);
  }
}

// Worst case for the region search: every one of the 2,000,000 faces is damage.
void BM_Quantify2MFacesAllDamaged(benchmark::State& state) {
  const ColoredMesh mesh = jointdq::testing::MakeGrid(
      1000, 1000, 0.5, {0.0, 0.0}, [](double, double) { return jointdq::testing::kDamageRed; });
  for (auto _ : state) {
    auto result = jointdq::quantify::Quantify(mesh, {});
    benchmark::DoNotOptimize(result.damage_area_mm2);
  }
}

// What `jointdq quantify big.ply --sweep ... --out colored.ply` does, end to end.
void BM_ReadQuantifyWrite2MFaces(benchmark::State& state) {
  const auto& path = LargePly();
  const auto out = std::filesystem::temp_directory_path() / "jointdq_bench_colored.ply";
  jointdq::quantify::QuantifyOptions options;
  options.sweep_thresholds = {190, 210, 230, 250};
  for (auto _ : state) {
    const ColoredMesh mesh = jointdq::ReadMesh(path);
    auto result = jointdq::quantify::Quantify(mesh, options);
    jointdq::WriteMesh(out, jointdq::quantify::PaintDamageGreen(mesh, result.face_is_damage));
    benchmark::DoNotOptimize(result.damage_area_mm2);
  }
}

}  // namespace

BENCHMARK(BM_ReadPly2MFaces)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_Quantify2MFaces)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_Quantify2MFacesAllDamaged)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadQuantifyWrite2MFaces)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_MAIN();
