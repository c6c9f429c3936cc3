#include "fleet/slurm.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>

#include "core/error.h"
#include "core/subprocess.h"

namespace jointdq::fleet {
namespace {

namespace fs = std::filesystem;

SlurmArray Array() {
  SlurmArray a;
  a.manifest = "/survey/joints.csv";
  a.manifest_digest = "0123456789abcdef";
  a.tasks = {0, 1, 2, 4};
  a.work_dir = "/survey/joints.slurm";
  a.submit_dir = "/survey/it's here";
  a.jointdq = "/usr/local/bin/jointdq";
  a.run_args = {"--marker-mm", "40", "--db", "postgresql://jdq@db/jointdq", "--site=Route 9"};
  a.sbatch_args = {"--partition=survey", "--time=30"};
  return a;
}

std::string Error(const SlurmArray& a) {
  try {
    a.Check();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Slurm, ArrayRangesAreSlurmsSyntax) {
  EXPECT_EQ(ArrayRanges({0}), "0");
  EXPECT_EQ(ArrayRanges({0, 1, 2, 3, 5, 7, 8, 9}), "0-3,5,7-9");
  EXPECT_EQ(ArrayRanges({2, 4, 6}), "2,4,6");
  EXPECT_EQ(ArrayRanges({}), "");
}

TEST(Slurm, ShellQuoteSurvivesBash) {
  const std::string nasty = "a b'c\"$HOME`ls`;\\";
  const ProgramResult r = RunProgram({"bash", "-c", "printf %s " + ShellQuote(nasty)});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, nasty);
}

TEST(Slurm, BatchScriptRunsEachLineAndRequeuesKilledTasks) {
  const std::string s = BatchScript(Array());
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  EXPECT_NE(s.find("#SBATCH --array=0-2,4\n"), std::string::npos) << s;
  EXPECT_NE(s.find("#SBATCH --cpus-per-task=2\n"), std::string::npos);
  EXPECT_NE(s.find("#SBATCH --requeue\n"), std::string::npos);
  EXPECT_NE(s.find("#SBATCH --output=/survey/joints.slurm/logs/task-%a.log\n"), std::string::npos);
  // The user's options come after jointdq's, so that theirs win (e.g. --cpus-per-task).
  EXPECT_GT(s.find("#SBATCH --partition=survey\n"), s.find("#SBATCH --array"));
  EXPECT_NE(s.find("cd '/survey/it'\\''s here' || exit 1\n"), std::string::npos) << s;
  EXPECT_NE(s.find("'/usr/local/bin/jointdq' run --manifest '/survey/joints.csv' "
                   "--manifest-digest 0123456789abcdef --manifest-task \"$SLURM_ARRAY_TASK_ID\" "
                   "--task-outcomes '/survey/joints.slurm/outcomes/'\"$SLURM_ARRAY_JOB_ID\" "
                   "'--marker-mm' '40' '--db' 'postgresql://jdq@db/jointdq' '--site=Route 9'\n"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("-lt 2 ]"), std::string::npos);
  EXPECT_NE(s.find("scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\""),
            std::string::npos);
  EXPECT_EQ(s.back(), '\n');
}

// The script, run by bash with a stand-in jointdq and scontrol: a task killed by a signal
// requeues itself until its restarts are used up; one that fails on its input does not.
TEST(Slurm, BatchScriptRequeuesOnlyKilledTasks) {
  const fs::path dir = fs::temp_directory_path() / "jointdq_slurm_test";
  fs::remove_all(dir);
  fs::create_directories(dir / "bin");
  const auto executable = [&](const std::string& name, const std::string& body) {
    std::ofstream(dir / "bin" / name) << "#!/bin/bash\n" << body;
    ::chmod((dir / "bin" / name).c_str(), 0755);
  };
  executable("jointdq", "echo \"$@\" >> " + (dir / "calls").string() + "\nexit $FAKE_STATUS\n");
  executable("scontrol", "echo \"$@\" >> " + (dir / "requeues").string() + "\n");
  SlurmArray a = Array();
  a.jointdq = dir / "bin" / "jointdq";
  a.submit_dir = dir;
  a.work_dir = dir / "work";
  a.run_args = {"--marker-mm", "40"};
  std::ofstream(dir / "job.sh") << BatchScript(a);
  const auto run = [&](int status, int restarts) {
    fs::remove(dir / "requeues");
    const std::string env = "PATH=" + (dir / "bin").string() +
                            ":/usr/bin:/bin SLURM_ARRAY_JOB_ID=77 SLURM_ARRAY_TASK_ID=4 "
                            "SLURM_RESTART_COUNT=" +
                            std::to_string(restarts) + " FAKE_STATUS=" + std::to_string(status);
    const ProgramResult r = RunProgram({"bash", "-c", env + " bash " + (dir / "job.sh").string()});
    std::ifstream in(dir / "requeues");
    std::string requeued;
    std::getline(in, requeued);
    return std::make_pair(r.exit_code, requeued);
  };
  EXPECT_EQ(run(0, 0), std::make_pair(0, std::string()));
  EXPECT_EQ(run(1, 0), std::make_pair(1, std::string()));
  EXPECT_EQ(run(137, 0), std::make_pair(137, std::string("requeue 77_4")));
  EXPECT_EQ(run(137, 1), std::make_pair(137, std::string("requeue 77_4")));
  EXPECT_EQ(run(137, 2), std::make_pair(137, std::string()));  // --max-requeues 2 used up
  std::ifstream calls(dir / "calls");
  std::string call;
  std::getline(calls, call);
  EXPECT_EQ(call,
            "run --manifest /survey/joints.csv --manifest-digest 0123456789abcdef "
            "--manifest-task 4 --task-outcomes " +
                (dir / "work" / "outcomes" / "77").string() + " --marker-mm 40");
  fs::remove_all(dir);
}

TEST(Slurm, BadArraysAreRefusedWithTheReason) {
  SlurmArray a = Array();
  a.tasks.clear();
  EXPECT_NE(Error(a).find("no joint of the manifest"), std::string::npos);
  a = Array();
  a.sbatch_args = {"partition=survey"};
  EXPECT_NE(Error(a).find("not an sbatch option"), std::string::npos);
  for (const std::string opt : {"--array=0-3", "-a", "--output=x", "-ox", "--wrap=ls"}) {
    a.sbatch_args = {opt};
    EXPECT_NE(Error(a).find("jointdq sets"), std::string::npos) << opt;
  }
  a = Array();
  a.work_dir = "relative/dir";
  EXPECT_NE(Error(a).find("not absolute"), std::string::npos);
  a = Array();
  a.work_dir = "/a b/dir";
  EXPECT_NE(Error(a).find("path with spaces"), std::string::npos);
  a = Array();
  a.run_args = {"--site", "two\nlines"};
  EXPECT_NE(Error(a).find("line break"), std::string::npos);
  EXPECT_EQ(Error(Array()), "no error");
}

TEST(Slurm, OutcomesRoundTripAndBadOnesAreNamed) {
  const fs::path dir = fs::temp_directory_path() / "jointdq_slurm_outcomes";
  fs::remove_all(dir);
  EXPECT_FALSE(ReadTaskOutcome(dir, 3));
  TaskOutcome done{3, "J-3", "/v/j3.mp4", "/r/j3", true, 2.5, true, "red", "", 1, "node7", 41.5};
  WriteTaskOutcome(dir, done);
  const auto back = ReadTaskOutcome(dir, 3);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->joint_id, "J-3");
  EXPECT_DOUBLE_EQ(back->jdi_percent, 2.5);
  EXPECT_TRUE(back->acceptable);
  EXPECT_EQ(back->restarts, 1);
  EXPECT_EQ(back->host, "node7");
  TaskOutcome failed{4, "J-4", "/v/j4.mp4", "/r/j4", false, 0, false, "", "no scale", 0, "n", 1};
  WriteTaskOutcome(dir, failed);
  EXPECT_EQ(ReadTaskOutcome(dir, 4)->error, "no scale");
  std::ofstream(OutcomePath(dir, 5)) << "{\"schema\": \"jointdq.task_outcome/1\"}";
  EXPECT_THROW((void)ReadTaskOutcome(dir, 5), InputError);
  std::ofstream(OutcomePath(dir, 6)) << "not json";
  EXPECT_THROW((void)ReadTaskOutcome(dir, 6), InputError);
  fs::copy_file(OutcomePath(dir, 3), OutcomePath(dir, 7));
  EXPECT_THROW((void)ReadTaskOutcome(dir, 7), InputError);  // another line's
  fs::remove_all(dir);
}

TEST(Slurm, MissingSlurmCommandsAreNamedBeforeAnythingIsSubmitted) {
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", "/nonexistent", 1);
  std::string message;
  try {
    (void)SubmitBatchScript("/tmp/job.sh");
  } catch (const InputError& e) {
    message = e.what();
  }
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(message.find("'sbatch' was not found on $PATH"), std::string::npos) << message;
  EXPECT_NE(message.find("--slurm-script"), std::string::npos) << message;
}

}  // namespace
}  // namespace jointdq::fleet
