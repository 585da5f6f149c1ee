// `icocal report --cal FILE --out report.html`: a printable, self-contained HTML report.
#include <cstdio>
#include <memory>

#include "app/commands.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/report.hpp"

namespace icocal::cli {
namespace {

struct ReportArgs {
  std::string calibration;
  std::string out;
};

int runReport(const ReportArgs& args) {
  auto cal = readCalibrationFile(args.calibration);
  if (!cal) {
    std::fprintf(stderr, "icocal report: %s\n", cal.error().message.c_str());
    return 1;
  }
  const std::string name = args.calibration.substr(args.calibration.find_last_of('/') + 1);
  if (auto s = writeTextFileAtomically(args.out, calibrationReportHtml(*cal, name)); !s) {
    std::fprintf(stderr, "icocal report: %s\n", s.error().message.c_str());
    return 1;
  }
  const Verdict v = judgeCalibration(*cal);
  std::fprintf(stderr, "icocal report: wrote %s (verdict: %s)\n", args.out.c_str(),
               v.good_enough ? "good enough" : "not good enough");
  return 0;
}

}  // namespace

void addReportCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = cli.add_subcommand("report", "Write a printable HTML report of a calibration file");
  cmd->add_option("--cal,-c", args->calibration, "Calibration file (*.icocal.json)")->required();
  cmd->add_option("--out,-o", args->out, "HTML file to write")->required();
  cmd->callback([&run, args] { run = [args] { return runReport(*args); }; });
}

}  // namespace icocal::cli
