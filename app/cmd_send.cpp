// `icocal send`: writes a calibration file's S and O into an Axivity AX3/AX6's own metadata
// (one `_icocal=` key, every other key kept as it was), then reads it back and compares.
#include <cstdio>
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "core/files/axivity_key.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "device/axivity.hpp"

namespace icocal::cli {
namespace {

struct SendArgs {
  std::string calibration;
  std::string source = "axivity";
};

int runSend(const SendArgs& args) {
  auto cal = readCalibrationFile(args.calibration);
  if (!cal) {
    std::fprintf(stderr, "icocal send: %s\n", cal.error().message.c_str());
    return 1;
  }
  std::string_view spec = args.source;
  if (spec.rfind("axivity", 0) != 0 || (spec.size() > 7 && spec[7] != ':')) {
    std::fprintf(stderr,
                 "icocal send: only an Axivity AX3/AX6 keeps a calibration: give --source "
                 "axivity:SERIAL or axivity:/dev/PORT (got '%s')\n",
                 args.source.c_str());
    return 2;
  }
  spec.remove_prefix(spec.size() > 7 ? 8 : 7);
  // The key carries S and O only: a calibration that needs more would be wrong on the device.
  if (auto key = icocalKeyValueFor(*cal, args.calibration); !key) {
    std::fprintf(stderr, "icocal send: %s\n", key.error().message.c_str());
    return 1;
  }
  // The date of the calibration (YYYY-MM-DD… in the file), as YYYYMMDD.
  std::string date;
  for (const char ch : cal->created) {
    if (ch >= '0' && ch <= '9') date += ch;
    if (date.size() == 8) break;
  }
  if (date.size() != 8) {
    std::fprintf(stderr, "icocal send: %s: its 'created' time '%s' has no date\n",
                 args.calibration.c_str(), cal->created.c_str());
    return 1;
  }
  if (!cal->sensor.serial.empty() && cal->sensor.transport == "serial" &&
      cal->sensor.profile.rfind("axivity", 0) != 0) {
    std::fprintf(stderr, "icocal send: note: %s was made on '%s' (%s), not on an Axivity device\n",
                 args.calibration.c_str(), cal->sensor.name.c_str(), cal->sensor.serial.c_str());
  }
  auto sent = axivity::sendCalibration(spec, cal->calibration(), date);
  if (!sent) {
    std::fprintf(stderr, "icocal send: %s\n", sent.error().message.c_str());
    return 1;
  }
  std::printf(
      "icocal send: %s %s on %s: metadata %zu -> %zu of %zu characters, read back and "
      "identical\n",
      sent->identity.ax6() ? "AX6" : "AX3", sent->identity.device_id.c_str(), sent->port.c_str(),
      sent->before.size(), sent->after.size(), kAxivityMetadataSize);
  std::printf("  _icocal=%s\n", sent->value.c_str());
  std::printf(
      "  The device's next recording carries it in its file header once it is set up "
      "(the set-up software's COMMIT writes the header; icocal never sends it).\n");
  return 0;
}

}  // namespace

void addSendCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<SendArgs>();
  auto* cmd = cli.add_subcommand(
      "send", "Write a calibration into an Axivity AX3/AX6's metadata (one _icocal key)");
  cmd->add_option("--cal,-c", args->calibration, "Calibration file (*.icocal.json)")->required();
  cmd->add_option("--source,-s", args->source,
                  "axivity:SERIAL, axivity:/dev/PORT, or axivity (the only one connected)");
  cmd->callback([&run, args] { run = [args] { return runSend(*args); }; });
}

}  // namespace icocal::cli
