// Running another program (sbatch, squeue, scontrol) without a shell: its arguments are passed
// as they are, never parsed or expanded, and what it prints is captured.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace jointdq {

struct ProgramResult {
  int exit_code = -1;  // 128 + signal number when the program was killed by a signal
  std::string out;     // what it printed on stdout
  std::string err;     // and on stderr
};

// The first executable file called `name` in the folders of $PATH (or `name` itself when it
// holds a '/' and is executable); nullopt when there is none.
[[nodiscard]] std::optional<std::filesystem::path> FindProgram(const std::string& name);

// Runs argv[0] (looked up in $PATH) with the arguments argv[1..], stdin closed, and waits for it.
// Throws InputError naming the program when it cannot be started (not found, not executable).
[[nodiscard]] ProgramResult RunProgram(const std::vector<std::string>& argv);

// The first line of `text` with surrounding white space removed (a program's message).
[[nodiscard]] std::string FirstLine(const std::string& text);

}  // namespace jointdq
