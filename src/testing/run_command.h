// Runs a shell command for end-to-end tests of the jointdq binary.
#pragma once

#include <string>

namespace jointdq::testing {

struct CommandResult {
  int exit_code = -1;  // 128 + signal number when the command was killed by a signal
  std::string output;  // stdout and stderr, interleaved
};

[[nodiscard]] CommandResult RunCommand(const std::string& command_line);

}  // namespace jointdq::testing
