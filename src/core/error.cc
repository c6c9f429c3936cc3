#include "core/error.h"

namespace jointdq {

InputError FileError(const std::filesystem::path& path, const std::string& problem) {
  return InputError(path.string() + ": " + problem);
}

}  // namespace jointdq
