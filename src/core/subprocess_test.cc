#include "core/subprocess.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace jointdq {
namespace {

TEST(Subprocess, ArgumentsAreNotParsedByAShell) {
  const ProgramResult r = RunProgram({"printf", "%s|", "a b", "$HOME", "'q'", ";ls"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "a b|$HOME|'q'|;ls|");
  EXPECT_EQ(r.err, "");
}

TEST(Subprocess, ExitStatusSignalAndBothStreams) {
  ProgramResult r = RunProgram({"sh", "-c", "echo out; echo err >&2; exit 7"});
  EXPECT_EQ(r.exit_code, 7);
  EXPECT_EQ(r.out, "out\n");
  EXPECT_EQ(r.err, "err\n");
  r = RunProgram({"sh", "-c", "kill -9 $$"});
  EXPECT_EQ(r.exit_code, 128 + 9);
  // Much output on both streams at once does not block.
  r = RunProgram({"sh", "-c", "head -c 300000 /dev/zero; head -c 300000 /dev/zero >&2"});
  EXPECT_EQ(r.out.size(), 300000u);
  EXPECT_EQ(r.err.size(), 300000u);
}

TEST(Subprocess, MissingProgramsAreNamed) {
  EXPECT_FALSE(FindProgram("jointdq-no-such-program"));
  EXPECT_TRUE(FindProgram("sh"));
  try {
    (void)RunProgram({"jointdq-no-such-program", "x"});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("jointdq-no-such-program: program not found"),
              std::string::npos);
  }
  EXPECT_EQ(FirstLine("\n  sbatch: error: Batch job submission failed  \nmore\n"),
            "sbatch: error: Batch job submission failed");
}

}  // namespace
}  // namespace jointdq
