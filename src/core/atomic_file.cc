#include "core/atomic_file.h"

#include <sys/statvfs.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "core/error.h"

namespace jointdq {
namespace {

std::filesystem::path TemporaryPathBeside(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return tmp;
}

}  // namespace

std::string WriteFailureCause(const std::filesystem::path& path) {
  const std::filesystem::path parent =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec)) {
    return "its folder '" + parent.string() + "' no longer exists (removed during the run?)";
  }
  struct statvfs fs {};
  if (::statvfs(parent.c_str(), &fs) == 0) {
    if ((fs.f_flag & ST_RDONLY) != 0) return "the folder is on a read-only file system";
    const unsigned long long free_bytes =
        static_cast<unsigned long long>(fs.f_bavail) * static_cast<unsigned long long>(fs.f_frsize);
    if (free_bytes < (4ull << 20)) {
      return "the disk is full (" + std::to_string(free_bytes / 1024) + " kB free)";
    }
  }
  if (::access(parent.c_str(), W_OK) != 0) return "the folder is not writable";
  return "";
}

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write) {
  if (path.empty()) throw InputError("output path is empty");
  const std::filesystem::path parent =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec)) {
    throw FileError(path, "cannot write: folder '" + parent.string() + "' does not exist");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw FileError(path, "cannot write: it is a folder");
  }
  const std::filesystem::path tmp = TemporaryPathBeside(path);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) {
        const std::string reason = std::strerror(errno);
        const std::string cause = WriteFailureCause(path);
        throw FileError(path, "cannot write: " + (cause.empty() ? reason : cause));
      }
      write(out);
      out.flush();
      if (!out) {
        const std::string cause = WriteFailureCause(path);
        throw FileError(path, "cannot write: " + (cause.empty() ? "the write failed" : cause));
      }
    }
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw FileError(path, "cannot write: " + ec.message());
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void WriteTextFileAtomically(const std::filesystem::path& path, std::string_view text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out.write(text.data(), text.size()); });
}

}  // namespace jointdq
