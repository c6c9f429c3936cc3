// A progress display for long steps: a redrawn line on a terminal, a line every few seconds
// otherwise (logs, CI). Writes to stderr so stdout stays for results.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace jointdq {

class Progress {
 public:
  Progress(std::string label, size_t total);
  ~Progress();
  // `done` of `total` finished; `detail` is shown after the counter (e.g. "loss 0.31").
  void Update(size_t done, const std::string& detail = "");
  void Finish(const std::string& detail = "");

  static std::string FormatDuration(double seconds);  // "1h02m", "3m05s", "12s"

 private:
  std::string label_;
  size_t total_;
  bool interactive_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace jointdq
