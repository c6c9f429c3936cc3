// Running a batch manifest on a Slurm cluster: one job-array task per joint (docs/fleet.md).
//
// `jointdq run --manifest joints.csv --slurm` writes a batch script and submits it with sbatch.
// Each task runs `jointdq run --manifest joints.csv --manifest-task K`, the same inspection a
// line of the manifest gets on one machine, into that line's report folder on shared storage,
// and leaves an outcome file (TaskOutcome) beside the logs. A task killed by a signal (the
// out-of-memory killer, a crashed node's restart) requeues itself and resumes from its finished
// stages, as a re-run of the same folder does. Slurm is driven through its own commands
// (sbatch, squeue, scontrol); jointdq keeps no queue of its own.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace jointdq::fleet {

// What one array job runs.
struct SlurmArray {
  std::filesystem::path manifest;        // absolute
  std::string manifest_digest;           // FileDigest of the manifest when submitted
  std::vector<int> tasks;                // the array indices: rows of the manifest (0-based)
  std::filesystem::path work_dir;        // absolute: logs/ and outcomes/<array job id>/ (shared)
  std::filesystem::path submit_dir;      // absolute: the tasks' working folder
  std::filesystem::path jointdq;         // absolute: the binary every node runs
  std::vector<std::string> run_args;     // the batch's `jointdq run` options, as given
  std::vector<std::string> sbatch_args;  // the user's sbatch options, e.g. "--partition=survey"
  int cpus_per_task = 2;
  int max_requeues = 2;  // a killed task requeues itself at most this often

  // Throws InputError naming the problem (no tasks, a relative path, an sbatch option that is
  // not an option or that jointdq sets itself: --array, --wrap, --output...).
  void Check() const;
};

// "0-3,5,7-9" for {0, 1, 2, 3, 5, 7, 8, 9}: Slurm's --array syntax. `indices` sorted, unique.
[[nodiscard]] std::string ArrayRanges(const std::vector<int>& indices);

// `text` in single quotes for bash, with every ' written '\''.
[[nodiscard]] std::string ShellQuote(const std::string& text);

// The batch script (bash with #SBATCH lines) for `array`.
[[nodiscard]] std::string BatchScript(const SlurmArray& array);

// The folder the tasks of array job `job_id` write their outcomes to.
[[nodiscard]] std::filesystem::path OutcomeDir(const std::filesystem::path& work_dir,
                                               const std::string& job_id);

// Throws InputError before anything is submitted when `program` (sbatch, squeue) is not on
// $PATH, saying what to install.
void RequireSlurmProgram(const std::string& program);

// Submits `script` with `sbatch --parsable` and returns the array job id. Throws InputError with
// sbatch's own message when it refuses.
[[nodiscard]] std::string SubmitBatchScript(const std::filesystem::path& script);

// Where an array stands in the queue.
struct ArrayProgress {
  int pending = 0;  // waiting to start, or requeued
  int running = 0;  // running, completing or being requeued
  [[nodiscard]] bool InQueue() const { return pending + running > 0; }
};

// The array's tasks still in the queue (squeue). Tasks that have ended are not listed; an
// array that has left the queue entirely has no tasks. Throws InputError when squeue fails
// for another reason than an id the controller has already forgotten.
[[nodiscard]] ArrayProgress QueryArray(const std::string& job_id);

// What a task leaves behind: written atomically when its inspection ends, one file per line.
struct TaskOutcome {
  int line = 0;  // in the manifest
  std::string joint_id, input, report_dir;
  bool succeeded = false;
  double jdi_percent = 0;
  bool acceptable = false;
  std::string decided_by;  // "red" or "probability"
  std::string error;       // when it failed
  int restarts = 0;        // SLURM_RESTART_COUNT: how often the task was requeued
  std::string host;
  double wall_s = 0;  // this attempt
};

[[nodiscard]] std::filesystem::path OutcomePath(const std::filesystem::path& outcome_dir, int line);
void WriteTaskOutcome(const std::filesystem::path& outcome_dir, const TaskOutcome& outcome);
// nullopt when the line has no outcome (yet); throws InputError for an unreadable one.
[[nodiscard]] std::optional<TaskOutcome> ReadTaskOutcome(const std::filesystem::path& outcome_dir,
                                                         int line);

}  // namespace jointdq::fleet
