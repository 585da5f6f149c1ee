// `icocal report --cal FILE --out report.html [--operator NAME] [--asset ID] [--notes TEXT]`:
// a printable, self-contained HTML report of at most two pages, with a signature line.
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
  ReportRecord record;
};

int runReport(const ReportArgs& args) {
  auto cal = readCalibrationFile(args.calibration);
  if (!cal) {
    std::fprintf(stderr, "icocal report: %s\n", cal.error().message.c_str());
    return 1;
  }
  const std::string name = args.calibration.substr(args.calibration.find_last_of('/') + 1);
  if (auto s =
          writeTextFileAtomically(args.out, calibrationReportHtml(*cal, name, {}, args.record));
      !s) {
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
  cmd->add_option("--operator", args->record.operator_name,
                  "who calibrated (printed on the report)");
  cmd->add_option("--asset", args->record.asset, "the device's asset number in the inventory");
  cmd->add_option("--notes", args->record.notes, "notes for the record");
  cmd->callback([&run, args] { run = [args] { return runReport(*args); }; });
}

}  // namespace icocal::cli
