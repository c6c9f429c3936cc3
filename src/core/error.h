// Errors that reach the user: each names the file (or option) and the problem in one line.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace jointdq {

// An error caused by the user's input (a file, an option). The CLI prints what() as one line
// and exits non-zero; library code throws it wherever input is found to be wrong.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "PATH: problem" — the one-line form every file error takes.
[[nodiscard]] InputError FileError(const std::filesystem::path& path, const std::string& problem);

}  // namespace jointdq
