// What the harnesses share. libFuzzer hands each harness bytes; most of jointdq's readers take a
// path, so the bytes go to a file in a private scratch folder first. A harness accepts exactly
// one kind of failure - the InputError every reader promises for bad input (a clear message
// naming the file) - and lets everything else through to libFuzzer: another exception, a crash,
// a sanitizer report, a hang (-timeout) or memory beyond -rss_limit_mb is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace jointdq::fuzz {

// A folder of this process's own under /dev/shm (or $TMPDIR, or /tmp), removed at exit.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    std::string base = "/tmp";
    if (std::filesystem::is_directory("/dev/shm")) {
      base = "/dev/shm";
    } else if (const char* t = std::getenv("TMPDIR")) {
      base = t;
    }
    std::string pattern = base + "/jointdq-fuzz-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) std::abort();
    static const std::filesystem::path made = pattern;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(made, ec);
    });
    return made;
  }();
  return dir;
}

// Writes `bytes` to ScratchDir()/name (replacing it) and returns the path.
inline std::filesystem::path WriteScratch(std::string_view name, std::string_view bytes) {
  const std::filesystem::path path = ScratchDir() / std::string(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// Inputs that stand for several files (an OBJ and its MTL, cameras.json and recon.json) hold
// them one after the other, separated by this line; the seeds in fuzz/corpus are written so.
inline constexpr std::string_view kPartSeparator = "\n--8<--\n";

// The first `n` parts of `bytes` (missing ones empty).
inline std::vector<std::string_view> SplitParts(std::string_view bytes, size_t n) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < n) {
    const size_t at = bytes.find(kPartSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(bytes.substr(0, at));
    bytes.remove_prefix(at + kPartSeparator.size());
  }
  parts.push_back(bytes);
  parts.resize(n);
  return parts;
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace jointdq::fuzz
