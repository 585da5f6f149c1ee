// Subcommands of the `icocal` CLI. Each add*Command registers its options on `cli` and sets
// `run` (from its callback) to the function that does the work and returns the exit status.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace icocal::cli {

using Run = std::function<int()>;

void addDesignCommand(CLI::App& cli, Run& run);
void addFitCommand(CLI::App& cli, Run& run);
void addDevicesCommand(CLI::App& cli, Run& run);  // with ICOCAL_WITH_DEVICES
void addStreamCommand(CLI::App& cli, Run& run);   // with ICOCAL_WITH_DEVICES
void addSendCommand(CLI::App& cli, Run& run);     // with ICOCAL_WITH_DEVICES
void addApplyCommand(CLI::App& cli, Run& run);
void addInfoCommand(CLI::App& cli, Run& run);
void addExportCommand(CLI::App& cli, Run& run);
void addReportCommand(CLI::App& cli, Run& run);
void addCalibrateCommand(CLI::App& cli, Run& run);
void addInspectCommand(CLI::App& cli, Run& run);
void addConvertCommand(CLI::App& cli, Run& run);
void addDemoCommand(CLI::App& cli, Run& run);
void addAutocalCommand(CLI::App& cli, Run& run);
void addSimulateCommand(CLI::App& cli, Run& run);

}  // namespace icocal::cli
