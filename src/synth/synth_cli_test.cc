// End-to-end tests of `jointdq synth`: exit codes and messages for bad input, and a small run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "testing/run_command.h"

namespace {

namespace fs = std::filesystem;

using RunResult = jointdq::testing::CommandResult;

RunResult Synth(const std::string& args) {
  return jointdq::testing::RunCommand(std::string(JOINTDQ_EXE) + " synth " + args);
}

fs::path Temp(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("jointdq_synth_cli_" + std::to_string(::getpid())) / name;
  fs::create_directories(p.parent_path());
  return p;
}

// The command line refuses the name itself (a CLI11 validation error, as for `run --mode`).
TEST(SynthCli, UnknownSurfaceIsAnError) {
  const RunResult r = Synth("--out " + Temp("a").string() + " --surface gravel");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_LT(r.exit_code, 128) << "not a crash";
  EXPECT_NE(r.output.find("--surface"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gravel"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Temp("a")));
}

TEST(SynthCli, NonPositiveSizesAreErrors) {
  for (const std::string& bad : {"--width 0", "--height -5", "--frames 0", "--max-height-mm 0"}) {
    const RunResult r = Synth("--out " + Temp("b").string() + " " + bad);
    EXPECT_EQ(r.exit_code, 1) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  }
}

TEST(SynthCli, UnwritableOutputIsAnError) {
  // A folder that cannot be created: its would-be parent is a file.
  const fs::path file = Temp("a-file");
  {
    std::FILE* f = std::fopen(file.c_str(), "w");
    std::fclose(f);
  }
  RunResult r = Synth("--out " + (file / "out").string() + " --frames 1 --width 64 --height 36");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot create folder"), std::string::npos) << r.output;
  // A folder with other files in it is not replaced.
  const fs::path busy = Temp("busy");
  fs::create_directories(busy);
  {
    std::FILE* f = std::fopen((busy / "keep.txt").c_str(), "w");
    std::fclose(f);
  }
  r = Synth("--out " + busy.string() + " --frames 1 --width 64 --height 36");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(fs::exists(busy / "keep.txt"));
}

TEST(SynthCli, SmallRunWritesTheContract) {
  // The output folder is created with its missing parents.
  const fs::path out = Temp("ok") / "joint" / "frames";
  const RunResult r = Synth("--out " + out.string() + " --frames 2 --width 96 --height 54 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"scene.json", "gt_mesh.ply", "annotations.via.json", "annotations.coco.json",
        "images/0000.png", "images/0001.png", "masks/0000.png", "masks/0001.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
}

}  // namespace
