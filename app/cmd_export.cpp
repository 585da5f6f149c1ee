// `icocal export`: a calibration file as a C header for firmware and/or its observations as CSV.
#include <cstdio>
#include <memory>

#include "app/commands.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"

namespace icocal::cli {
namespace {

struct ExportArgs {
  std::string calibration;
  std::string c_header;
  std::string observations;
  std::string prefix = "ICOCAL";
};

int runExport(const ExportArgs& args) {
  if (args.c_header.empty() && args.observations.empty()) {
    std::fprintf(stderr,
                 "icocal export: nothing to do: give --c-header FILE and/or "
                 "--observations FILE\n");
    return 2;
  }
  if (!isValidCPrefix(args.prefix)) {
    std::fprintf(stderr,
                 "icocal export: --prefix '%s' is not usable in C: use capitals, digits "
                 "and '_' (not first a digit), at most 32\n",
                 args.prefix.c_str());
    return 2;
  }
  auto cal = readCalibrationFile(args.calibration);
  if (!cal) {
    std::fprintf(stderr, "icocal export: %s\n", cal.error().message.c_str());
    return 1;
  }
  if (!args.c_header.empty()) {
    if (auto s = writeTextFileAtomically(args.c_header, calibrationCHeader(*cal, args.prefix));
        !s) {
      std::fprintf(stderr, "icocal export: %s\n", s.error().message.c_str());
      return 1;
    }
    std::fprintf(stderr, "icocal export: wrote %s\n", args.c_header.c_str());
  }
  if (!args.observations.empty()) {
    if (auto s = writeTextFileAtomically(args.observations, observationsCsv(*cal)); !s) {
      std::fprintf(stderr, "icocal export: %s\n", s.error().message.c_str());
      return 1;
    }
    std::fprintf(stderr, "icocal export: wrote %s (%zu poses)\n", args.observations.c_str(),
                 cal->observations.size());
  }
  return 0;
}

}  // namespace

void addExportCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd = cli.add_subcommand("export",
                                 "Write a calibration as a C header for firmware "
                                 "and/or its observations as CSV");
  cmd->add_option("--cal,-c", args->calibration, "Calibration file (*.icocal.json)")->required();
  cmd->add_option("--c-header", args->c_header,
                  "C header to write (constants and an apply "
                  "function)");
  cmd->add_option("--prefix", args->prefix, "Prefix of the C names (default ICOCAL)");
  cmd->add_option("--observations", args->observations, "CSV of the observations to write");
  cmd->callback([&run, args] { run = [args] { return runExport(*args); }; });
}

}  // namespace icocal::cli
