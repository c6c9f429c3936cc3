// The jointdq subcommands. Each Add*Command registers its options and a callback that only
// validates them and calls one library function; errors surface as exceptions to main().
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace jointdq::app {

void AddQuantifyCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddTrainCommand(CLI::App& app);
void AddImportWeightsCommand(CLI::App& app);
void AddAverageModelsCommand(CLI::App& app);
void AddSegmentCommand(CLI::App& app);
void AddEvaluate2dCommand(CLI::App& app);
void AddReconstructCommand(CLI::App& app);
void AddHistoryCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);

// The arguments jointdq was started with, argv[0] included (`run --slurm` forwards them).
void SetInvocation(int argc, char** argv);
[[nodiscard]] const std::vector<std::string>& Invocation();

}  // namespace jointdq::app
