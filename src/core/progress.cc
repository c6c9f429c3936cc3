#include "core/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace jointdq {

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)),
      total_(total),
      interactive_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_ - std::chrono::hours(1)) {}

Progress::~Progress() {
  if (!finished_ && interactive_) std::fputc('\n', stderr);
}

std::string Progress::FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%lds", s);
  }
  return buf;
}

void Progress::Update(size_t done, const std::string& detail) {
  const auto now = std::chrono::steady_clock::now();
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  if (since_print < (interactive_ ? 0.2 : 10.0) && done < total_) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double eta = done > 0 ? elapsed * static_cast<double>(total_ - done) / done : NAN;
  constexpr int kWidth = 24;
  const int filled = total_ > 0 ? static_cast<int>(kWidth * done / total_) : kWidth;
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%s [%s] %zu/%zu %s ETA %s%s", interactive_ ? "\r" : "", label_.c_str(),
               bar.c_str(), done, total_, detail.c_str(), FormatDuration(eta).c_str(),
               interactive_ ? "\x1b[K" : "\n");
  std::fflush(stderr);
}

void Progress::Finish(const std::string& detail) {
  if (finished_) return;
  finished_ = true;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s done in %s %s%s\n", interactive_ ? "\r" : "", label_.c_str(),
               FormatDuration(elapsed).c_str(), detail.c_str(), interactive_ ? "\x1b[K" : "");
}

}  // namespace jointdq
