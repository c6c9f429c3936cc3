#include "pipeline/stage_runner.h"

#include <fmt/core.h>

#include <fstream>
#include <optional>
#include <system_error>

#include "core/atomic_file.h"
#include "core/bounded_json.h"
#include "core/file_digest.h"
#include "reconstruct/frames.h"

namespace fs = std::filesystem;

namespace jointdq::pipeline {

nlohmann::json FileStamp(const fs::path& p) {
  std::error_code ec;
  auto file = [&](const fs::path& f) {
    const std::optional<std::string> digest = FileDigest(f);
    return nlohmann::json{{"bytes", fs::file_size(f, ec)},
                          {"digest", digest ? nlohmann::json(*digest) : nlohmann::json()}};
  };
  if (fs::is_regular_file(p, ec)) return file(p);
  nlohmann::json j = nlohmann::json::object();
  if (fs::is_directory(p, ec)) {
    nlohmann::json files = nlohmann::json::array();
    for (const fs::path& f : reconstruct::ListImages(p)) {
      nlohmann::json one = file(f);
      one["name"] = f.filename().string();
      files.push_back(std::move(one));
    }
    j["files"] = std::move(files);
  }
  return j;
}

StageRunner::StageRunner(fs::path report_dir, bool force, bool quiet, int stages)
    : dir_(std::move(report_dir)),
      path_(dir_ / kStateDir / kStagesFile),
      quiet_(quiet),
      total_(stages) {
  std::error_code ec;
  if (!force && fs::exists(path_, ec)) {
    std::ifstream in(path_);
    BoundedJson parsed = ParseBoundedJson(in);
    // Unreadable, malformed or absurdly nested: every stage re-runs.
    state_ = parsed.ok() ? std::move(parsed.value) : nlohmann::json::object();
  }
  if (!state_.is_object()) state_ = nlohmann::json::object();
  // A record is {"key", "seconds", "extra"}; any other shape (found by fuzz/stage_record_fuzz:
  // "seconds" holding an object threw past the runner) is forgotten, so that stage re-runs.
  for (auto it = state_.begin(); it != state_.end();) {
    const nlohmann::json& r = *it;
    const bool well_formed = r.is_object() && r.contains("key") && r.contains("seconds") &&
                             r["seconds"].is_number() &&
                             (!r.contains("extra") || r["extra"].is_object());
    it = well_formed ? std::next(it) : state_.erase(it);
  }
}

bool StageRunner::WouldReuse(const CachedStage& stage) const {
  std::error_code ec;
  bool present = true;
  for (const fs::path& p : stage.required) present = present && fs::exists(p, ec);
  return present && state_.contains(stage.name) &&
         state_[stage.name].value("key", nlohmann::json()) == stage.key;
}

StageRunner::Started StageRunner::Start(const CachedStage& stage) {
  Begin(stage.name);
  Started s;
  s.name = stage.name;
  s.key = stage.key;
  s.index = index_;
  s.start = Clock::now();
  if (WouldReuse(stage)) {
    s.reused = true;
    return s;
  }
  RemoveReport();
  if (state_.erase(stage.name) > 0) Save();
  std::error_code ec;
  for (const fs::path& p : stage.outputs) fs::remove_all(p, ec);
  s.run = std::async(std::launch::async, [run = stage.run] {
    StageOutcome outcome = run();
    return Started::Done{std::move(outcome), Clock::now()};
  });
  return s;
}

bool StageRunner::Finish(Started& s, Clock::time_point since, double* overlap_s) {
  if (s.finished_) return s.reused;
  s.finished_ = true;
  if (overlap_s) *overlap_s = 0;
  if (s.reused) {
    reused_.push_back(s.name);
    End(s.index, s.name, 0, "reused");
    return true;
  }
  Started::Done done = s.run.get();  // rethrows the run's exception
  const double seconds = std::chrono::duration<double>(done.end - s.start).count();
  const double overlap = std::chrono::duration<double>(done.end - std::max(since, s.start)).count();
  if (overlap_s) *overlap_s = std::max(0.0, overlap);
  state_[s.name] = {{"key", s.key}, {"seconds", seconds}, {"extra", done.outcome.extra}};
  Save();
  End(s.index, s.name, seconds, done.outcome.note);
  return false;
}

bool StageRunner::RunCached(const CachedStage& stage) {
  Begin(stage.name);
  const auto t0 = Clock::now();
  if (WouldReuse(stage)) {
    reused_.push_back(stage.name);
    End(index_, name_, 0, "reused");
    return true;
  }
  std::error_code ec;
  RemoveReport();
  if (state_.erase(stage.name) > 0) Save();
  for (const fs::path& p : stage.outputs) fs::remove_all(p, ec);
  StageOutcome outcome = stage.run();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  state_[stage.name] = {{"key", stage.key}, {"seconds", seconds}, {"extra", outcome.extra}};
  Save();
  End(index_, name_, seconds, outcome.note);
  return false;
}

void StageRunner::RunAlways(const std::string& name, const std::function<std::string()>& run) {
  Begin(name);
  const auto t0 = Clock::now();
  const std::string note = run();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  always_seconds_[name] = seconds;
  End(index_, name_, seconds, note);
}

double StageRunner::Seconds(const std::string& name) const {
  if (const auto it = always_seconds_.find(name); it != always_seconds_.end()) return it->second;
  return state_.contains(name) ? state_[name].value("seconds", 0.0) : 0.0;
}

nlohmann::json StageRunner::Extra(const std::string& name) const {
  return state_.contains(name) ? state_[name].value("extra", nlohmann::json::object())
                               : nlohmann::json::object();
}

void StageRunner::RemoveReport() const {
  std::error_code ec;
  fs::remove(dir_ / "report.json", ec);
  fs::remove(dir_ / "report.html", ec);
}

void StageRunner::Begin(const std::string& name) {
  ++index_;
  name_ = name;
  if (!quiet_) fmt::print(stderr, "[{}/{}] {}...\n", index_, total_, name);
}

void StageRunner::End(int index, const std::string& name, double seconds,
                      const std::string& note) const {
  if (!quiet_) {
    fmt::print(stderr, "[{}/{}] {} {} ({:.1f} s)\n", index, total_, name,
               note.empty() ? "done" : note, seconds);
  }
}

void StageRunner::Save() const {
  std::error_code ec;
  fs::create_directories(path_.parent_path(), ec);
  WriteTextFileAtomically(path_, state_.dump(1) + "\n");
}

}  // namespace jointdq::pipeline
