// The report folder's stage record (REPORT/.jointdq/stages.json), read by every re-run to decide
// what to reuse.
#include <filesystem>

#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "pipeline/stage_runner.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  namespace pipeline = jointdq::pipeline;
  const std::filesystem::path report = ScratchDir() / "report";
  std::filesystem::create_directories(report / pipeline::kStateDir);
  WriteScratch(std::string("report/") + pipeline::kStateDir + "/" + pipeline::kStagesFile,
               AsText(data, size));
  try {
    pipeline::StageRunner runner(report, /*force=*/false, /*quiet=*/true, 1);
    (void)runner.Seconds("segment");
    (void)runner.Extra("segment");
    const pipeline::CachedStage stage{
        "segment", {{"frames", 12}}, {}, {}, [] { return pipeline::StageOutcome{}; }};
    (void)runner.RunCached(stage);
  } catch (const jointdq::InputError&) {
  }
  return 0;
}
