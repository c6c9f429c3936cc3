// The stages of `jointdq run` and what makes one reusable (docs/architecture.md, "Reuse").
// A cached stage has a name, a key (everything its outputs depend on: input digests, options,
// the jointdq version) and a run function. StageRunner is the one place that decides reuse,
// invalidates a stage and the report after it, removes a re-run stage's old outputs, times the
// stages, records them in REPORT_DIR/.jointdq/stages.json and prints "[i/N] stage...".
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace jointdq::pipeline {

inline constexpr const char* kStateDir = ".jointdq";
inline constexpr const char* kStagesFile = "stages.json";

// What a stage's run function reports: a note for the display ("12 keyframes") and details kept
// with the stage in stages.json (read back with StageRunner::Extra when the stage is reused).
struct StageOutcome {
  std::string note;
  nlohmann::json extra = nlohmann::json::object();
};

struct CachedStage {
  std::string name;
  nlohmann::json key;
  std::vector<std::filesystem::path> outputs;  // removed before the stage runs again
  // Outputs that must still exist for the stage to be reused (a deleted mesh re-runs it).
  std::vector<std::filesystem::path> required;
  std::function<StageOutcome()> run;
};

class StageRunner {
 public:
  // `force`: ignore the recorded stages, every stage runs. `stages`: N of the display.
  StageRunner(std::filesystem::path report_dir, bool force, bool quiet, int stages);

  // Reuses the stage when it finished earlier with the same key and its required outputs exist
  // (returns true); otherwise removes the report (it no longer matches what the folder will
  // hold), forgets the stage, removes its outputs, runs it and records it. A run that throws
  // is not recorded.
  bool RunCached(const CachedStage& stage);
  // Whether RunCached or Start would reuse the stage now.
  [[nodiscard]] bool WouldReuse(const CachedStage& stage) const;

  // A cached stage that runs on another thread between Start and Finish, beside what the caller
  // runs meanwhile (jointdq run's segmentation beside the reconstruction). Start decides reuse
  // and removes the old outputs as RunCached does, and prints the stage's first line; Finish
  // waits for it, records it and prints its last line. The stage's time is its own, from Start
  // to the end of its run. Destroying a started stage that was not finished waits for its run.
  class Started {
   public:
    [[nodiscard]] bool finished() const { return finished_; }

   private:
    friend class StageRunner;
    struct Done {
      StageOutcome outcome;
      std::chrono::steady_clock::time_point end;
    };
    std::string name;
    nlohmann::json key;
    int index = 0;
    bool reused = false;
    bool finished_ = false;
    std::chrono::steady_clock::time_point start;
    std::future<Done> run;
  };
  [[nodiscard]] Started Start(const CachedStage& stage);
  // Returns whether the stage was reused, and the seconds by which its run overlapped
  // `since` (the start of what ran beside it) in *overlap_s. Rethrows the run's exception (the
  // stage is then not recorded). Finishing twice does nothing.
  bool Finish(Started& stage, std::chrono::steady_clock::time_point since,
              double* overlap_s = nullptr);

  // A stage that always runs (nothing to reuse); its note comes from `run`.
  void RunAlways(const std::string& name, const std::function<std::string()>& run);

  // Seconds of a stage: what it took when it ran (reused stages: the run that made them).
  [[nodiscard]] double Seconds(const std::string& name) const;
  [[nodiscard]] nlohmann::json Extra(const std::string& name) const;
  [[nodiscard]] const std::vector<std::string>& reused() const { return reused_; }
  // REPORT_DIR/.jointdq/stages.json: it exists once a stage has finished (a run that fails
  // before that removes the report folder it created).
  [[nodiscard]] std::filesystem::path stages_file() const { return path_; }
  // report.json and report.html: removed whenever a stage re-runs.
  void RemoveReport() const;

 private:
  using Clock = std::chrono::steady_clock;
  void Begin(const std::string& name);
  void End(int index, const std::string& name, double seconds, const std::string& note) const;
  void Save() const;

  std::filesystem::path dir_, path_;
  nlohmann::json state_ = nlohmann::json::object();
  bool quiet_;
  int total_, index_ = 0;
  std::string name_;
  std::map<std::string, double> always_seconds_;
  std::vector<std::string> reused_;
};

// What a finished stage depended on: a file's size and the digest of its contents, or for a
// folder of frames each image's name, size and digest. An edited or replaced input re-runs the
// stages after it; the same files moved, copied or touched do not (nor does a report folder
// moved with its frames).
[[nodiscard]] nlohmann::json FileStamp(const std::filesystem::path& path);

}  // namespace jointdq::pipeline
