// `icocal simulate`: a free-living recording with a known calibration, as .cwa or CSV, for
// trying `autocal`, for the tests and for the benchmark (docs/autocal.md).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <locale>
#include <sstream>

#include "app/commands.hpp"
#include "core/capture/free_living.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/cwa_writer.hpp"
#include "core/files/export.hpp"

namespace icocal::cli {
namespace {

struct SimulateArgs {
  std::string out;
  double days = 7.0;
  double rate_hz = 100.0;
  std::uint64_t seed = 1;
  std::uint64_t truth_seed = 0;  ///< 0: same as seed
  double non_wear_hours = FreeLivingOptions{}.non_wear_hours;
  double idle_sleep_minutes = 0.0;
  bool no_temperature = false;
  std::string truth_out;
  std::string only;      ///< "", "table" (non-wear only), "still-up" (one side of the sphere)
  std::string key_from;  ///< a calibration file whose _icocal key the .cwa header carries
};

int runSimulate(const SimulateArgs& a) {
  if (!(a.days > 0 && a.days <= 31) || !(a.rate_hz > 0)) {
    std::fprintf(stderr, "icocal simulate: --days must be 0 to 31 and --rate positive\n");
    return 2;
  }
  FreeLivingOptions o;
  o.days = a.days;
  o.rate_hz = a.rate_hz;
  o.seed = a.seed;
  o.non_wear_hours = a.non_wear_hours;
  o.idle_sleep_minutes = a.idle_sleep_minutes;
  if (a.only == "table") {
    o.non_wear_hours = 24.0;
  } else if (!a.only.empty() && a.only != "still-up") {
    std::fprintf(stderr, "icocal simulate: --only takes table or still-up\n");
    return 2;
  }
  const TemperatureCalibration truth =
      FreeLivingSimulator::randomTruth(a.truth_seed ? a.truth_seed : a.seed);
  FreeLivingSimulator sim(truth, o);
  const bool cwa = a.out.size() > 4 && a.out.compare(a.out.size() - 4, 4, ".cwa") == 0;
  if (!a.key_from.empty() && !cwa) {
    std::fprintf(stderr, "icocal simulate: --key-from needs a .cwa output (a CSV has no header)\n");
    return 2;
  }
  std::unique_ptr<CwaWriter> writer;
  std::ofstream csv;
  if (cwa) {
    CwaWriterOptions w;
    w.rate_hz = a.rate_hz;
    w.range_g = o.range_g;
    w.device_id = static_cast<std::uint32_t>(10000 + a.seed % 50000);
    if (!a.key_from.empty()) {
      // As a device that `icocal send` wrote to puts the key in its next recording's header.
      auto cal = readCalibrationFile(a.key_from);
      if (!cal) {
        std::fprintf(stderr, "icocal simulate: %s\n", cal.error().message.c_str());
        return 1;
      }
      auto value = icocalKeyValueFor(*cal, a.key_from);
      if (!value) {
        std::fprintf(stderr, "icocal simulate: %s\n", value.error().message.c_str());
        return 1;
      }
      w.annotation = {{"_study", "icocal simulate"}, {"_icocal", *value}};
    }
    auto created = CwaWriter::create(a.out, w);
    if (!created) {
      std::fprintf(stderr, "icocal simulate: %s\n", created.error().message.c_str());
      return 1;
    }
    writer = std::move(*created);
  } else {
    csv.open(a.out, std::ios::binary);
    if (!csv) {
      std::fprintf(stderr, "icocal simulate: cannot write %s\n", a.out.c_str());
      return 1;
    }
    csv.imbue(std::locale::classic());
    csv << "t,x,y,z,temperature\n";
    csv.precision(10);
  }
  Sample s;
  std::uint64_t n = 0;
  while (sim.next(s)) {
    if (a.no_temperature) s.temperature = NAN;
    if (a.only == "still-up") {  // the wrist never turns over: z ≥ 0.2 g always
      s.axes = {0.1 * std::sin(s.t * 1e-4), 0.05, 0.99};
      s.axes[0] += 0.003 * std::sin(s.t * 7.1);
    }
    if (a.only == "table") {
      // Non-wear on a table all week, the device sleeping: it repeats one reading.
      s.axes = {0.012, -0.004, 1.021};
    }
    ++n;
    if (writer) {
      if (auto st = writer->add(s); !st) {
        std::fprintf(stderr, "icocal simulate: %s\n", st.error().message.c_str());
        return 1;
      }
    } else {
      csv << std::fixed << s.t << ',' << s.axes[0] << ',' << s.axes[1] << ',' << s.axes[2] << ',';
      if (std::isnan(s.temperature))
        csv << "nan\n";
      else
        csv << s.temperature << '\n';
    }
  }
  if (writer) {
    if (auto st = writer->close(); !st) {
      std::fprintf(stderr, "icocal simulate: %s\n", st.error().message.c_str());
      return 1;
    }
  } else {
    csv.close();
    if (!csv) {
      std::fprintf(stderr, "icocal simulate: writing %s failed\n", a.out.c_str());
      return 1;
    }
  }
  nlohmann::ordered_json j;
  const Params12 p = truth.toParams();
  j["S"] = {{truth.base.S(0, 0), truth.base.S(0, 1), truth.base.S(0, 2)},
            {truth.base.S(1, 0), truth.base.S(1, 1), truth.base.S(1, 2)},
            {truth.base.S(2, 0), truth.base.S(2, 1), truth.base.S(2, 2)}};
  j["O"] = {p(6), p(7), p(8)};
  j["temperature_coefficients"] = {p(9), p(10), p(11)};
  j["reference_temperature_c"] = truth.reference_c;
  j["samples"] = n;
  j["days"] = a.days;
  if (!a.truth_out.empty()) {
    if (auto st = writeTextFileAtomically(a.truth_out, j.dump(2) + "\n"); !st) {
      std::fprintf(stderr, "icocal simulate: %s\n", st.error().message.c_str());
      return 1;
    }
  }
  std::printf("wrote %s: %llu samples, %.1f days at %g Hz\n", a.out.c_str(),
              static_cast<unsigned long long>(n), a.days, a.rate_hz);
  return 0;
}

}  // namespace

void addSimulateCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = cli.add_subcommand(
      "simulate", "Write a simulated free-living recording with a known calibration (.cwa or CSV)");
  cmd->add_option("--out,-o", args->out, "Output: FILE.cwa (Axivity AX3) or a CSV")->required();
  cmd->add_option("--days", args->days, "Days of wear (default 7)");
  cmd->add_option("--rate", args->rate_hz, "Sample rate in Hz (default 100)");
  cmd->add_option("--seed", args->seed, "Seed of the schedule and the noise (default 1)");
  cmd->add_option("--truth-seed", args->truth_seed,
                  "Seed of the true calibration (default: --seed)");
  cmd->add_option("--non-wear-hours", args->non_wear_hours, "Hours a day on a table (default 3)");
  cmd->add_option("--idle-sleep-minutes", args->idle_sleep_minutes,
                  "Minutes per table bout in which the device repeats its reading (default 0)");
  cmd->add_flag("--no-temperature", args->no_temperature, "Write no temperature (CSV: nan)");
  cmd->add_option("--only", args->only,
                  "A degenerate week: table (non-wear only) or still-up (one side of the sphere)");
  cmd->add_option("--truth", args->truth_out, "Write the true S, O, K as JSON");
  cmd->add_option("--key-from", args->key_from,
                  ".cwa: carry this calibration's _icocal key in the header, as a device that "
                  "`icocal send` wrote to does (for --cal auto)");
  cmd->callback([&run, args] { run = [args] { return runSimulate(*args); }; });
}

}  // namespace icocal::cli
