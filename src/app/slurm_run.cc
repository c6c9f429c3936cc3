#include "app/slurm_run.h"

#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <set>
#include <thread>

#include "app/commands.h"
#include "app/run_output.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/file_digest.h"
#include "fleet/slurm.h"
#include "history/history.h"
#include "history/history_location.h"

namespace jointdq::app {
namespace {

namespace fs = std::filesystem;

// The `jointdq run` options of this invocation that every task gets: all but the manifest
// (the script names it absolute) and the ones that only steer the submission.
std::vector<std::string> ForwardedRunArgs(const std::vector<std::string>& invocation) {
  static const std::set<std::string> kWithValue = {
      "--manifest",     "--sbatch",        "--slurm-script",    "--slurm-dir",
      "--max-requeues", "--manifest-task", "--manifest-digest", "--task-outcomes"};
  static const std::set<std::string> kFlags = {"--slurm", "--wait"};
  std::vector<std::string> out;
  size_t i = 0;
  while (i < invocation.size() && invocation[i] != "run") ++i;
  for (++i; i < invocation.size(); ++i) {
    const std::string& a = invocation[i];
    const std::string name = a.substr(0, a.find('='));
    if (kFlags.count(a)) continue;
    if (kWithValue.count(name)) {
      if (name == a) ++i;  // "--option VALUE"
      continue;
    }
    out.push_back(a);
  }
  return out;
}

std::string HostName() {
  char buf[256] = {};
  return ::gethostname(buf, sizeof(buf) - 1) == 0 ? std::string(buf) : std::string("?");
}

int RestartCount() {
  const char* v = std::getenv("SLURM_RESTART_COUNT");
  return v ? std::atoi(v) : 0;
}

// The history every task records into must be writable before anything is submitted.
void CheckHistoryForTasks(const std::vector<pipeline::ManifestRow>& rows,
                          const pipeline::InspectOptions& defaults) {
  bool any = false;
  for (const pipeline::ManifestRow& r : rows) any |= r.error.empty() && !r.options.joint_id.empty();
  if (!any) return;
  const std::string db = defaults.history_db.string();
  if (history::IsPostgresUri(db) && history::UriHasPassword(db)) {
    throw InputError("--db " + history::MaskUriPassword(db) +
                     ": the URI holds a password, which --slurm would write into the batch "
                     "script; give it to the nodes in ~/.pgpass (or PGPASSFILE) instead "
                     "(docs/fleet.md)");
  }
  if (defaults.history_db.empty()) {
    fmt::print(stderr,
               "jointdq: warning: the joints have ids but no --db was given: each node records "
               "into its own $HOME/.local/share/jointdq/history.sqlite unless $HOME is shared; "
               "give --db postgresql://... (docs/fleet.md)\n");
  }
  (void)history::HistoryDb::Open(
      defaults.history_db.empty() ? history::DefaultHistoryDbPath() : defaults.history_db,
      /*create=*/true);
}

std::vector<BatchSummaryRow> CollectOutcomes(const std::vector<pipeline::ManifestRow>& rows,
                                             const fs::path& outcome_dir,
                                             const fs::path& work_dir) {
  std::vector<BatchSummaryRow> summary;
  for (size_t i = 0; i < rows.size(); ++i) {
    const pipeline::ManifestRow& r = rows[i];
    BatchSummaryRow row{r.line, r.options.joint_id, r.options.input.string(), std::nullopt, false,
                        r.error};
    if (r.error.empty()) {
      std::optional<fleet::TaskOutcome> o;
      try {
        o = fleet::ReadTaskOutcome(outcome_dir, r.line);
      } catch (const InputError& e) {
        row.error = e.what();
      }
      if (o && o->succeeded) {
        row.jdi_percent = o->jdi_percent;
        row.acceptable = o->acceptable;
      } else if (o) {
        row.error = o->error;
      } else if (row.error.empty()) {
        row.error = fmt::format(
            "no outcome: the task was cancelled, timed out or killed too often (see {})",
            (work_dir / "logs" / fmt::format("task-{}.log", i)).string());
      }
    }
    summary.push_back(std::move(row));
  }
  return summary;
}

// Polls squeue until the array has left the queue.
void WaitForArray(const std::string& job_id, const fs::path& outcome_dir, size_t tasks,
                  bool quiet) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  bool seen = false;
  std::string last;
  for (;;) {
    const fleet::ArrayProgress p = fleet::QueryArray(job_id);
    seen |= p.InQueue();
    size_t outcomes = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(outcome_dir, ec)) outcomes += e.is_regular_file();
    if (!p.InQueue() &&
        (seen || outcomes >= tasks || Clock::now() - start > std::chrono::minutes(1))) {
      return;
    }
    const std::string now =
        fmt::format("{} pending, {} running, {} finished", p.pending, p.running, outcomes);
    if (!quiet && now != last) fmt::print(stderr, "  array {}: {}\n", job_id, now);
    last = now;
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
}

}  // namespace

void RunManifestOnSlurm(const fs::path& manifest_arg, const pipeline::InspectOptions& defaults,
                        const SlurmRunOptions& slurm) {
  const bool submit = slurm.script.empty();
  if (slurm.wait && !submit) {
    throw InputError("--wait waits for a submitted array: not with --slurm-script");
  }
  if (submit) {
    fleet::RequireSlurmProgram("sbatch");
    if (slurm.wait) fleet::RequireSlurmProgram("squeue");
  }
  const fs::path manifest = fs::absolute(manifest_arg).lexically_normal();
  const std::vector<pipeline::ManifestRow> rows = pipeline::ReadManifest(manifest, defaults);
  const std::optional<std::string> digest = FileDigest(manifest);
  if (!digest) throw FileError(manifest, "cannot be read");

  fleet::SlurmArray array;
  array.manifest = manifest;
  array.manifest_digest = *digest;
  int not_submitted = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].error.empty()) {
      array.tasks.push_back(static_cast<int>(i));
    } else {
      fmt::print(stderr, "jointdq: error: {} (not submitted)\n", rows[i].error);
      ++not_submitted;
    }
  }
  array.work_dir = fs::absolute(slurm.work_dir.empty()
                                    ? manifest.parent_path() / (manifest.stem().string() + ".slurm")
                                    : slurm.work_dir)
                       .lexically_normal();
  array.submit_dir = fs::current_path();
  array.jointdq = fs::read_symlink("/proc/self/exe");
  array.run_args = ForwardedRunArgs(Invocation());
  array.sbatch_args = slurm.sbatch_args;
  array.cpus_per_task = defaults.threads;
  array.max_requeues = slurm.max_requeues;
  const std::string script = fleet::BatchScript(array);  // checks the array
  CheckHistoryForTasks(rows, defaults);

  // The tasks' log folder, made only once the script could be written where asked.
  const auto make_log_dir = [&] {
    std::error_code ec;
    fs::create_directories(array.work_dir / "logs", ec);
    if (ec) throw FileError(array.work_dir, "cannot create the folder: " + ec.message());
  };
  if (submit) make_log_dir();
  const fs::path script_path = submit ? array.work_dir / "job.sh" : slurm.script;
  WriteTextFileAtomically(script_path, script);
  if (!submit) make_log_dir();
  if (!submit) {
    fmt::print("jointdq run --manifest {}: wrote {} ({} tasks); submit it with: sbatch {}\n",
               manifest.string(), script_path.string(), array.tasks.size(), script_path.string());
  } else {
    const std::string id = fleet::SubmitBatchScript(script_path);
    const fs::path outcome_dir = fleet::OutcomeDir(array.work_dir, id);
    fmt::print("jointdq run --manifest {}: submitted array job {} ({} tasks: --array={})\n",
               manifest.string(), id, array.tasks.size(), fleet::ArrayRanges(array.tasks));
    fmt::print("  logs         {}\n", (array.work_dir / "logs").string());
    fmt::print("  outcomes     {}\n", outcome_dir.string());
    std::fflush(stdout);
    if (slurm.wait) {
      WaitForArray(id, outcome_dir, array.tasks.size(), defaults.quiet);
      const int failed = PrintBatchSummary(
          fmt::format("jointdq run --manifest {} (array job {})", manifest.string(), id),
          CollectOutcomes(rows, outcome_dir, array.work_dir));
      if (failed > 0) {
        throw InputError(
            fmt::format("{} of {} joints failed (see the table above)", failed, rows.size()));
      }
      return;
    }
  }
  if (not_submitted > 0) {
    throw InputError(fmt::format("{} of {} lines of {} cannot run and were left out (see above)",
                                 not_submitted, rows.size(), manifest.string()));
  }
}

void RunManifestTask(const fs::path& manifest, const pipeline::InspectOptions& defaults,
                     const ManifestTask& task) {
  if (task.outcome_dir.empty()) throw InputError("--manifest-task needs --task-outcomes DIR");
  const std::vector<pipeline::ManifestRow> rows = pipeline::ReadManifest(manifest, defaults);
  if (FileDigest(manifest).value_or("") != task.manifest_digest) {
    throw FileError(manifest,
                    "changed since the array was submitted: the task's line may be another "
                    "joint now; submit the manifest again");
  }
  if (task.index < 0 || static_cast<size_t>(task.index) >= rows.size()) {
    throw FileError(manifest,
                    fmt::format("has no joint {} (it lists {})", task.index, rows.size()));
  }
  const pipeline::ManifestRow& row = rows[static_cast<size_t>(task.index)];
  fleet::TaskOutcome outcome;
  outcome.line = row.line;
  outcome.joint_id = row.options.joint_id;
  outcome.input = row.options.input.string();
  outcome.report_dir = row.options.report_dir.string();
  outcome.restarts = RestartCount();
  outcome.host = HostName();
  const auto start = std::chrono::steady_clock::now();
  const auto finish = [&](const std::string& error) {
    outcome.error = error;
    outcome.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fleet::WriteTaskOutcome(task.outcome_dir, outcome);
  };
  try {
    if (!row.error.empty()) throw InputError(row.error);
    const pipeline::InspectResult r = pipeline::RunInspection(row.options);
    outcome.succeeded = true;
    outcome.jdi_percent = r.decided.jdi_percent;
    outcome.acceptable = r.decided.acceptable;
    outcome.decided_by = pipeline::JdiModeName(r.decided_by);
    if (!row.options.quiet) PrintInspection(r, row.options);
  } catch (const InputError& e) {
    finish(e.what());
    throw;
  } catch (const std::exception& e) {
    finish(std::string("internal error: ") + e.what());
    throw;
  }
  finish("");
}

}  // namespace jointdq::app
