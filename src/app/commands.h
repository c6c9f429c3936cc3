// The jointdq subcommands. Each Add*Command registers its options and a callback that only
// validates them and calls one library function; errors surface as exceptions to main().
#pragma once

#include <CLI/CLI.hpp>

namespace jointdq::app {

void AddQuantifyCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddTrainCommand(CLI::App& app);
void AddImportWeightsCommand(CLI::App& app);
void AddSegmentCommand(CLI::App& app);
void AddEvaluate2dCommand(CLI::App& app);
void AddReconstructCommand(CLI::App& app);
void AddHistoryCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);

}  // namespace jointdq::app
