#include "core/atomic_file.h"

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
      if (!out) throw FileError(path, std::string("cannot write: ") + std::strerror(errno));
      write(out);
      out.flush();
      if (!out) throw FileError(path, "cannot write: the write failed (disk full?)");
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
