#include "pipeline/stage_runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <stdexcept>

namespace fs = std::filesystem;

namespace jointdq::pipeline {
namespace {

class StageRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("stage_runner_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static void Touch(const fs::path& p) { std::ofstream(p) << "x"; }

  // A stage writing `out`; counts its runs.
  CachedStage Stage(const nlohmann::json& key, const fs::path& out, int& runs) const {
    return {"make", key, {out}, {out}, [&runs, out] {
              ++runs;
              Touch(out);
              return StageOutcome{"made", {{"runs", runs}}};
            }};
  }
  fs::path dir_;
};

TEST_F(StageRunnerTest, ReusesAFinishedStageWithTheSameKey) {
  int runs = 0;
  const fs::path out = dir_ / "out.txt";
  {
    StageRunner stages(dir_, /*force=*/false, /*quiet=*/true, 1);
    EXPECT_FALSE(stages.RunCached(Stage({{"a", 1}}, out, runs)));
  }
  StageRunner again(dir_, false, true, 1);
  EXPECT_TRUE(again.RunCached(Stage({{"a", 1}}, out, runs)));
  EXPECT_EQ(runs, 1);
  EXPECT_EQ(again.reused(), std::vector<std::string>{"make"});
  EXPECT_EQ(again.Extra("make").value("runs", 0), 1);
}

TEST_F(StageRunnerTest, AnotherKeyForceOrAMissingOutputRunsItAgainAndDropsTheReport) {
  int runs = 0;
  const fs::path out = dir_ / "out.txt";
  StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 1}}, out, runs));
  Touch(dir_ / "report.json");
  EXPECT_FALSE(StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 2}}, out, runs)));
  EXPECT_EQ(runs, 2);
  EXPECT_FALSE(fs::exists(dir_ / "report.json"));
  EXPECT_FALSE(StageRunner(dir_, /*force=*/true, true, 1).RunCached(Stage({{"a", 2}}, out, runs)));
  EXPECT_EQ(runs, 3);
  fs::remove(out);
  EXPECT_FALSE(StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 2}}, out, runs)));
  EXPECT_EQ(runs, 4);
}

TEST_F(StageRunnerTest, AFailedRunIsNotRecordedAndItsOldOutputsAreGone) {
  int runs = 0;
  const fs::path out = dir_ / "out.txt";
  StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 1}}, out, runs));
  StageRunner failing(dir_, false, true, 1);
  EXPECT_THROW(failing.RunCached({"make",
                                  {{"a", 2}},
                                  {out},
                                  {out},
                                  []() -> StageOutcome { throw std::runtime_error("bad input"); }}),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(out));
  // The stage is forgotten: even its old key runs it again.
  EXPECT_FALSE(StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 1}}, out, runs)));
  EXPECT_EQ(runs, 2);
}

TEST_F(StageRunnerTest, AnUnreadableRecordRunsEveryStage) {
  int runs = 0;
  const fs::path out = dir_ / "out.txt";
  StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 1}}, out, runs));
  std::ofstream(dir_ / kStateDir / kStagesFile) << "{ not json";
  EXPECT_FALSE(StageRunner(dir_, false, true, 1).RunCached(Stage({{"a", 1}}, out, runs)));
  EXPECT_EQ(runs, 2);
  // Nested 10^5 deep (copying such a value would overflow the stack): also just re-runs.
  std::ofstream(dir_ / kStateDir / kStagesFile)
      << "{\"a\": {\"extra\": " << std::string(100000, '[') << std::string(100000, ']') << "}}";
  StageRunner deep(dir_, false, true, 1);
  EXPECT_TRUE(deep.Extra("a").empty());
  EXPECT_FALSE(deep.RunCached(Stage({{"a", 1}}, out, runs)));
  EXPECT_EQ(runs, 3);
  // Records of another shape (found by fuzz/stage_record_fuzz): forgotten, the stage re-runs.
  for (const char* record : {R"({"a": 5})", R"({"a": {"key": {"a": 1}, "seconds": {"x": 1}}})",
                             R"({"a": {"key": {"a": 1}, "seconds": 2, "extra": [1]}})"}) {
    std::ofstream(dir_ / kStateDir / kStagesFile) << record;
    StageRunner odd(dir_, false, true, 1);
    EXPECT_EQ(odd.Seconds("a"), 0.0) << record;
    EXPECT_TRUE(odd.Extra("a").empty()) << record;
    EXPECT_FALSE(odd.RunCached(Stage({{"a", 1}}, out, runs))) << record;
  }
}

// A stage started in the background runs beside another one run meanwhile: the background run
// goes on while the foreground one waits for it, is recorded when finished, and is reused next
// time. Its failure is rethrown by Finish and not recorded, and its old outputs are gone.
TEST_F(StageRunnerTest, AStartedStageRunsBesideAnotherAndIsRecordedWhenFinished) {
  const fs::path out = dir_ / "out.txt", other = dir_ / "other.txt";
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> runs{0};
  const CachedStage background{"background", {{"a", 1}}, {out}, {}, [&] {
                                 released.wait();  // until the other stage lets it go on
                                 ++runs;
                                 Touch(out);
                                 return StageOutcome{"made", {{"runs", runs.load()}}};
                               }};
  {
    StageRunner stages(dir_, false, true, 2);
    EXPECT_FALSE(stages.WouldReuse(background));
    StageRunner::Started started = stages.Start(background);
    EXPECT_FALSE(started.finished());
    int other_runs = 0;
    const auto since = std::chrono::steady_clock::now();
    double overlap = -1;
    EXPECT_FALSE(stages.RunCached({"other", {{"b", 1}}, {other}, {}, [&] {
                                     ++other_runs;
                                     release.set_value();
                                     EXPECT_FALSE(stages.Finish(started, since, &overlap));
                                     EXPECT_TRUE(fs::exists(out));  // finished, written
                                     Touch(other);
                                     return StageOutcome{};
                                   }}));
    EXPECT_TRUE(started.finished());
    EXPECT_GE(overlap, 0.0);
    EXPECT_FALSE(stages.Finish(started, since));  // a second Finish does nothing
    EXPECT_EQ(runs.load(), 1);
    EXPECT_EQ(other_runs, 1);
    EXPECT_EQ(stages.Extra("background").value("runs", 0), 1);
    EXPECT_GE(stages.Seconds("background"), 0.0);
  }
  {
    StageRunner again(dir_, false, true, 2);
    EXPECT_TRUE(again.WouldReuse(background));
    StageRunner::Started reused = again.Start(background);
    EXPECT_TRUE(again.Finish(reused, std::chrono::steady_clock::now()));
    EXPECT_EQ(runs.load(), 1);
    EXPECT_EQ(again.reused(), std::vector<std::string>{"background"});
  }
  StageRunner failing(dir_, false, true, 1);
  StageRunner::Started bad =
      failing.Start({"background", {{"a", 2}}, {out}, {}, []() -> StageOutcome {
                       throw std::runtime_error("bad input");
                     }});
  EXPECT_FALSE(fs::exists(out));  // removed before the run
  EXPECT_THROW(failing.Finish(bad, std::chrono::steady_clock::now()), std::runtime_error);
  EXPECT_FALSE(StageRunner(dir_, false, true, 1).WouldReuse(background));
}

TEST_F(StageRunnerTest, SecondsOfAStageThatAlwaysRuns) {
  StageRunner stages(dir_, false, true, 1);
  stages.RunAlways("sum", [] { return std::string("done"); });
  EXPECT_GE(stages.Seconds("sum"), 0.0);
  EXPECT_EQ(stages.Seconds("never"), 0.0);
  EXPECT_TRUE(stages.reused().empty());
}

}  // namespace
}  // namespace jointdq::pipeline
