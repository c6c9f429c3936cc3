#include "fleet/slurm.h"

#include <fmt/core.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/subprocess.h"

namespace jointdq::fleet {
namespace fs = std::filesystem;

namespace {

// sbatch options jointdq writes itself: a user's value would break the array or its logs.
const std::set<std::string>& ReservedSbatchOptions() {
  static const std::set<std::string> kReserved = {
      "-a",           "--array", "-o",          "--output",   "-e",     "--error", "-D",
      "--chdir",      "--wrap",  "--open-mode", "--parsable", "-W",     "--wait",  "--requeue",
      "--no-requeue", "-J",      "--job-name",  "-i",         "--input"};
  return kReserved;
}

std::string OptionName(const std::string& arg) {
  const size_t eq = arg.find('=');
  std::string name = arg.substr(0, eq);
  // Short options with a value attached ("-pdebug", "-c2") are named by their first letter.
  if (name.size() > 2 && name[0] == '-' && name[1] != '-') name = name.substr(0, 2);
  return name;
}

}  // namespace

void SlurmArray::Check() const {
  if (tasks.empty()) throw InputError("--slurm: no joint of the manifest can be run");
  for (const fs::path* p : {&manifest, &work_dir, &submit_dir, &jointdq}) {
    if (!p->is_absolute()) throw InputError("--slurm: path " + p->string() + " is not absolute");
  }
  if (work_dir.string().find_first_of(" \t\n\r") != std::string::npos) {
    throw InputError("--slurm-dir " + work_dir.string() +
                     ": Slurm's #SBATCH lines cannot hold a path with spaces; choose another "
                     "folder");
  }
  if (manifest_digest.empty()) throw InputError("--slurm: the manifest's digest is missing");
  if (cpus_per_task < 1) throw InputError("--slurm: --threads must be at least 1");
  if (max_requeues < 0) throw InputError("--max-requeues must be >= 0");
  for (const std::string& a : sbatch_args) {
    if (a.size() < 2 || a[0] != '-' || a.find_first_of("\n\r") != std::string::npos) {
      throw InputError("--sbatch '" + a +
                       "': not an sbatch option (give each one whole, e.g. "
                       "--sbatch=--partition=survey)");
    }
    if (ReservedSbatchOptions().count(OptionName(a))) {
      throw InputError("--sbatch '" + a + "': jointdq sets " + OptionName(a) +
                       " itself (the array, its logs and working folder)");
    }
  }
  for (const std::string& a : run_args) {
    if (a.find_first_of("\n\r") != std::string::npos) {
      throw InputError("--slurm: an option holds a line break: '" + a + "'");
    }
  }
}

std::string ArrayRanges(const std::vector<int>& indices) {
  std::string out;
  for (size_t i = 0; i < indices.size();) {
    size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += j == i ? std::to_string(indices[i]) : fmt::format("{}-{}", indices[i], indices[j]);
    i = j + 1;
  }
  return out;
}

std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

fs::path OutcomeDir(const fs::path& work_dir, const std::string& job_id) {
  return work_dir / "outcomes" / job_id;
}

std::string BatchScript(const SlurmArray& a) {
  a.Check();
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# jointdq: one Slurm array task per joint of " << a.manifest.string() << ".\n"
    << "# Written by `jointdq run --manifest ... --slurm`; submit with `sbatch THIS_FILE`.\n"
    << "# Task K runs line K of the manifest (0 = its first joint) into that line's report\n"
    << "# folder; a task killed by a signal requeues itself (at most " << a.max_requeues
    << " times) and resumes\n# from its finished stages.\n"
    << "#SBATCH --job-name=jointdq\n"
    << "#SBATCH --array=" << ArrayRanges(a.tasks) << "\n"
    << "#SBATCH --cpus-per-task=" << a.cpus_per_task << "\n"
    << "#SBATCH --requeue\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --output=" << (a.work_dir / "logs" / "task-%a.log").string() << "\n";
  for (const std::string& opt : a.sbatch_args) s << "#SBATCH " << opt << "\n";
  s << "set -u\n"
    << "cd " << ShellQuote(a.submit_dir.string()) << " || exit 1\n"
    << "echo \"== jointdq task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} on $(hostname), "
       "attempt $(( ${SLURM_RESTART_COUNT:-0} + 1 )), $(date -u +%FT%TZ)\"\n"
    << ShellQuote(a.jointdq.string()) << " run --manifest " << ShellQuote(a.manifest.string())
    << " --manifest-digest " << a.manifest_digest
    << " --manifest-task \"$SLURM_ARRAY_TASK_ID\" --task-outcomes "
    << ShellQuote((a.work_dir / "outcomes").string() + "/") << "\"$SLURM_ARRAY_JOB_ID\"";
  for (const std::string& arg : a.run_args) s << " " << ShellQuote(arg);
  s << "\nstatus=$?\n"
    << "if [ \"$status\" -ge 128 ] && [ \"${SLURM_RESTART_COUNT:-0}\" -lt " << a.max_requeues
    << " ]; then\n"
    << "  echo \"jointdq: the task was killed (status $status): requeued, it resumes from its "
       "finished stages\"\n"
    << "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"\n"
    << "fi\n"
    << "exit \"$status\"\n";
  return s.str();
}

void RequireSlurmProgram(const std::string& program) {
  if (!FindProgram(program)) {
    throw InputError("--slurm: '" + program +
                     "' was not found on $PATH: run this on a machine with Slurm's commands "
                     "(Debian: slurm-client), or write the batch script with --slurm-script "
                     "FILE and submit it yourself");
  }
}

std::string SubmitBatchScript(const fs::path& script) {
  RequireSlurmProgram("sbatch");
  const ProgramResult r = RunProgram({"sbatch", "--parsable", script.string()});
  if (r.exit_code != 0) {
    const std::string why = FirstLine(r.err.empty() ? r.out : r.err);
    throw InputError("sbatch refused the job (status " + std::to_string(r.exit_code) +
                     "): " + (why.empty() ? "no message" : why));
  }
  // --parsable prints "jobid" or "jobid;cluster".
  std::string id = FirstLine(r.out);
  id = id.substr(0, id.find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError("sbatch printed no job id: '" + FirstLine(r.out) + "'");
  }
  return id;
}

ArrayProgress QueryArray(const std::string& job_id) {
  RequireSlurmProgram("squeue");
  const ProgramResult r =
      RunProgram({"squeue", "--noheader", "--array", "--jobs=" + job_id, "--format=%T"});
  ArrayProgress p;
  if (r.exit_code != 0) {
    // The controller forgets a finished job after MinJobAge (300 s by default).
    if (r.err.find("Invalid job id") != std::string::npos) return p;
    throw InputError("squeue failed (status " + std::to_string(r.exit_code) +
                     "): " + FirstLine(r.err));
  }
  std::istringstream lines(r.out);
  std::string state;
  while (std::getline(lines, state)) {
    state = FirstLine(state);
    if (state.empty()) continue;
    if (state.rfind("PENDING", 0) == 0 || state.rfind("REQUEUE", 0) == 0) {
      ++p.pending;
    } else {
      ++p.running;
    }
  }
  return p;
}

fs::path OutcomePath(const fs::path& outcome_dir, int line) {
  return outcome_dir / fmt::format("line-{}.json", line);
}

void WriteTaskOutcome(const fs::path& outcome_dir, const TaskOutcome& o) {
  std::error_code ec;
  fs::create_directories(outcome_dir, ec);
  if (ec) throw FileError(outcome_dir, "cannot create the outcome folder: " + ec.message());
  nlohmann::json j = {{"schema", "jointdq.task_outcome/1"},
                      {"line", o.line},
                      {"joint_id", o.joint_id},
                      {"input", o.input},
                      {"report_dir", o.report_dir},
                      {"succeeded", o.succeeded},
                      {"restarts", o.restarts},
                      {"host", o.host},
                      {"wall_s", o.wall_s}};
  if (o.succeeded) {
    j["jdi_percent"] = o.jdi_percent;
    j["acceptable"] = o.acceptable;
    j["decided_by"] = o.decided_by;
  } else {
    j["error"] = o.error;
  }
  WriteTextFileAtomically(OutcomePath(outcome_dir, o.line), j.dump(2) + "\n");
}

std::optional<TaskOutcome> ReadTaskOutcome(const fs::path& outcome_dir, int line) {
  const fs::path path = OutcomePath(outcome_dir, line);
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  try {
    if (!j.is_object() || j.value("schema", "") != "jointdq.task_outcome/1") {
      throw FileError(path, "not a jointdq task outcome");
    }
    TaskOutcome o;
    o.line = j.at("line").get<int>();
    o.joint_id = j.at("joint_id").get<std::string>();
    o.input = j.at("input").get<std::string>();
    o.report_dir = j.at("report_dir").get<std::string>();
    o.succeeded = j.at("succeeded").get<bool>();
    o.restarts = j.at("restarts").get<int>();
    o.host = j.at("host").get<std::string>();
    o.wall_s = j.at("wall_s").get<double>();
    if (o.succeeded) {
      o.jdi_percent = j.at("jdi_percent").get<double>();
      o.acceptable = j.at("acceptable").get<bool>();
      o.decided_by = j.at("decided_by").get<std::string>();
    } else {
      o.error = j.at("error").get<std::string>();
    }
    if (o.line != line) throw FileError(path, "holds the outcome of another line");
    return o;
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path, std::string("not a jointdq task outcome (") + e.what() + ")");
  }
}

}  // namespace jointdq::fleet
