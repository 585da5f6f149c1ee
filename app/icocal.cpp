// icocal: calibrate a triaxial accelerometer from the command line.
#include <cstdio>
#include <exception>

#include "app/commands.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"icocal: accelerometer calibration with the icosahedron design (Ye & Su 2015)"};
  cli.require_subcommand(1);
  cli.set_version_flag("--version", ICOCAL_VERSION);

  icocal::cli::Run run;
  icocal::cli::addDesignCommand(cli, run);
  icocal::cli::addFitCommand(cli, run);
#ifdef ICOCAL_WITH_DEVICES
  icocal::cli::addDevicesCommand(cli, run);
  icocal::cli::addStreamCommand(cli, run);
  icocal::cli::addSendCommand(cli, run);
#endif
  icocal::cli::addApplyCommand(cli, run);
  icocal::cli::addInfoCommand(cli, run);
  icocal::cli::addExportCommand(cli, run);
  icocal::cli::addReportCommand(cli, run);
  icocal::cli::addCalibrateCommand(cli, run);
  icocal::cli::addInspectCommand(cli, run);
  icocal::cli::addConvertCommand(cli, run);
  icocal::cli::addDemoCommand(cli, run);
  icocal::cli::addAutocalCommand(cli, run);
  icocal::cli::addSimulateCommand(cli, run);

  CLI11_PARSE(cli, argc, argv);
  try {
    return run ? run() : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "icocal: %s\n", e.what());
    return 1;
  }
}
