// `jointdq run --manifest joints.csv --slurm`: the batch as a Slurm job array, and the one task
// of it that each array element runs (fleet/slurm.h, docs/fleet.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/inspect.h"

namespace jointdq::app {

struct SlurmRunOptions {
  bool submit = false;                   // --slurm
  std::vector<std::string> sbatch_args;  // --sbatch
  std::filesystem::path script;          // --slurm-script: write it, submit nothing
  std::filesystem::path work_dir;        // --slurm-dir
  bool wait = false;
  int max_requeues = 2;

  [[nodiscard]] bool Wanted() const { return submit || !script.empty(); }
};

// One array element: the manifest line it runs and where its outcome goes.
struct ManifestTask {
  int index = -1;  // row of the manifest (0-based); -1: not a task
  std::string manifest_digest;
  std::filesystem::path outcome_dir;
};

// Submits (or only writes, with --slurm-script) one array task per runnable line of `manifest`,
// with `defaults` for every line. Lines that cannot run are reported by line number and left
// out; the rest are submitted. With --wait, waits and prints the batch summary. Throws
// InputError before anything is submitted when sbatch is missing or the history database
// cannot be written.
void RunManifestOnSlurm(const std::filesystem::path& manifest,
                        const pipeline::InspectOptions& defaults, const SlurmRunOptions& slurm);

// Runs line `task.index` of `manifest` as `jointdq run --manifest` would, and writes its
// outcome (fleet::TaskOutcome) into task.outcome_dir, also when it fails.
void RunManifestTask(const std::filesystem::path& manifest,
                     const pipeline::InspectOptions& defaults, const ManifestTask& task);

}  // namespace jointdq::app
