// `icocal devices` (what can be opened) and `icocal stream` (open a source, stream for a while,
// report rate, counts and losses; optionally record to CSV).
#include <chrono>
#include <cstdio>
#include <optional>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "device/profile.hpp"
#include "device/recorder.hpp"
#include "device/source.hpp"

namespace icocal::cli {
namespace {

struct DevicesArgs {
  bool json = false;
  std::string profile_dir;
};

int runDevices(const DevicesArgs& args) {
  SourceOptions options;
  options.profile_dir = args.profile_dir;
  const std::string dir = profileDirectory(options);
  const ProfileSet profiles = loadProfiles(dir);
  const std::vector<SourceEntry> entries = enumerateSources(profiles, options);
  if (args.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const SourceEntry& e : entries) {
      char ids[16];
      std::snprintf(ids, sizeof ids, "%04x:%04x", e.info.vid, e.info.pid);
      list.push_back({{"spec", e.spec},
                      {"name", e.info.name},
                      {"transport", transportName(e.info.transport)},
                      {"vid_pid", ids},
                      {"serial", e.info.serial},
                      {"path", e.info.path},
                      {"profile", e.info.profile},
                      {"matched", e.matched},
                      {"note", e.note}});
    }
    std::printf("%s\n", list.dump(2).c_str());
    return 0;
  }
  std::printf("%-34s %-8s %s\n", "SOURCE", "KIND", "DEVICE");
  for (const SourceEntry& e : entries) {
    std::printf("%-34s %-8s %s", e.spec.c_str(), transportName(e.info.transport),
                e.info.name.c_str());
    if (!e.note.empty()) std::printf("  (%s)", e.note.c_str());
    std::printf("\n");
  }
  // Where the profiles that matched these devices came from, and any that could not be read.
  std::printf("\ndevice profiles: %s (%zu loaded)\n", dir.c_str(), profiles.profiles.size());
  for (const Error& problem : profiles.problems)
    std::fprintf(stderr, "icocal devices: %s\n", problem.message.c_str());
  return 0;
}

struct StreamArgs {
  std::string source = "sim";
  double seconds = 5.0;
  std::string record;
  bool json = false;
  std::string profile;
  std::string profile_dir;
  double sim_rate_hz = 100.0;
  double sim_speed = 1.0;
  double sim_pose_error_mg = SimulatedSensor::kMemsPoseErrorG * 1e3;
  double sim_noise_correlation_s = SimulatedSensor::kMemsNoiseCorrelationS;
  bool fast = false;
};

int runStream(const StreamArgs& args) {
  if (!(args.seconds > 0.0) || args.seconds > 86400.0) {
    std::fprintf(stderr, "icocal stream: --seconds must be in (0, 86400] (got %g)\n", args.seconds);
    return 2;
  }
  if (!(args.sim_speed >= 1.0) || args.sim_speed > 1000.0) {
    std::fprintf(stderr, "icocal stream: --sim-speed must be in [1, 1000] (got %g)\n",
                 args.sim_speed);
    return 2;
  }
  SourceOptions options;
  options.profile = args.profile;
  options.profile_dir = args.profile_dir;
  options.sim_rate_hz = args.sim_rate_hz;
  options.sim_speed = args.sim_speed;
  options.sim_pose_error_g = args.sim_pose_error_mg / 1e3;
  options.sim_noise_correlation_s = args.sim_noise_correlation_s;
  options.replay_speed = args.fast ? 0.0 : 1.0;
  auto opened = openSource(args.source, options);
  if (!opened) {
    std::fprintf(stderr, "icocal stream: %s\n", opened.error().message.c_str());
    return 1;
  }
  ImuSource& source = **opened;
  Status started = source.start();
  if (!started) {
    std::fprintf(stderr, "icocal stream: %s\n", started.error().message.c_str());
    return 1;
  }

  std::optional<CsvRecorder> recorder;
  Status record_status = Ok{};
  std::vector<Sample> batch(4096);
  std::uint64_t count = 0;
  double t_first = 0.0, t_last = 0.0;
  auto consume = [&](std::size_t n) {
    if (n == 0) return;
    if (count == 0) t_first = batch[0].t;
    t_last = batch[n - 1].t;
    count += n;
    if (args.record.empty() || !record_status) return;
    if (!recorder) {
      auto created = CsvRecorder::create(args.record, source.info(), batch[0].hasTemperature());
      if (!created) {
        record_status = created.error();
        return;
      }
      recorder.emplace(std::move(created).value());
    }
    record_status = recorder->write(std::span<const Sample>(batch.data(), n));
  };

  const auto begin = std::chrono::steady_clock::now();
  const auto end = begin + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(args.seconds));
  while (std::chrono::steady_clock::now() < end) {
    const std::size_t n = source.read(batch);
    consume(n);
    const ConnectionStatus s = source.status();
    if (n == 0 && (s == ConnectionStatus::Ended || s == ConnectionStatus::Failed)) break;
    if (n < batch.size()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const ConnectionStatus final_status = source.status();
  const std::string message = source.statusMessage();
  source.stop();
  for (std::size_t n; (n = source.read(batch)) > 0;) consume(n);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (!args.record.empty() && record_status && !recorder) {  // no samples: header only
    auto created = CsvRecorder::create(args.record, source.info(), false);
    if (created) {
      recorder.emplace(std::move(created).value());
    } else {
      record_status = created.error();
    }
  }
  if (recorder && record_status) record_status = recorder->close();

  const SourceCounters c = source.counters();
  const double rate =
      count > 1 && t_last > t_first ? static_cast<double>(count - 1) / (t_last - t_first) : 0.0;
  const std::uint64_t dropped = c.dropped_gap + c.dropped_full;
  const DeviceInfo& info = source.info();
  if (args.json) {
    nlohmann::json j = {{"source", args.source},
                        {"device", info.name},
                        {"transport", transportName(info.transport)},
                        {"units", info.units},
                        {"samples", count},
                        {"seconds", elapsed},
                        {"rate_hz", rate},
                        {"nominal_rate_hz", info.rate_hz},
                        {"dropped", dropped},
                        {"dropped_gap", c.dropped_gap},
                        {"dropped_full", c.dropped_full},
                        {"malformed", c.malformed},
                        {"reconnects", c.reconnects},
                        {"status", statusName(final_status)},
                        {"message", message}};
    if (!args.record.empty()) j["record"] = args.record;
    if (!record_status) j["record_error"] = record_status.error().message;
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("source      %s: %s (%s)\n", args.source.c_str(), info.name.c_str(),
                transportName(info.transport));
    std::printf("samples     %llu in %.2f s\n", static_cast<unsigned long long>(count), elapsed);
    std::printf("rate        %.2f Hz from the timestamps (nominal %.1f Hz)\n", rate, info.rate_hz);
    std::printf("dropped     %llu (%llu lost in sequence gaps, %llu by a full buffer)\n",
                static_cast<unsigned long long>(dropped),
                static_cast<unsigned long long>(c.dropped_gap),
                static_cast<unsigned long long>(c.dropped_full));
    std::printf("malformed   %llu reports or lines\n",
                static_cast<unsigned long long>(c.malformed));
    if (c.reconnects) {
      std::printf("reconnects  %llu\n", static_cast<unsigned long long>(c.reconnects));
    }
    std::printf("status      %s%s%s\n", statusName(final_status), message.empty() ? "" : ": ",
                message.c_str());
    if (!args.record.empty() && record_status) {
      std::printf("recorded    %s (t in s, axes in %s)\n", args.record.c_str(), info.units.c_str());
    }
  }
  if (!record_status) {
    std::fprintf(stderr, "icocal stream: %s\n", record_status.error().message.c_str());
    return 1;
  }
  return final_status == ConnectionStatus::Failed ? 1 : 0;
}

}  // namespace

void addDevicesCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<DevicesArgs>();
  CLI::App* cmd = cli.add_subcommand(
      "devices", "List sources that can be opened: the simulator, HID, USB and serial devices");
  cmd->add_flag("--json", args->json, "Print the list as JSON");
  cmd->add_option("--profiles", args->profile_dir, "Directory of device profiles (*.json)");
  cmd->callback([args, &run] { run = [args] { return runDevices(*args); }; });
}

void addStreamCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<StreamArgs>();
  CLI::App* cmd = cli.add_subcommand(
      "stream", "Stream a source for a while and report rate, counts and losses");
  cmd->add_option("--source", args->source,
                  "sim, sim:SEED, replay:FILE, hid:VID:PID[:SERIAL], usb:VID:PID, "
                  "serial:PORT[:BAUD]")
      ->capture_default_str();
  cmd->add_option("--seconds", args->seconds, "How long to stream (s)")->capture_default_str();
  cmd->add_option("--record", args->record, "Also write the samples to this CSV file");
  cmd->add_flag("--json", args->json,
                "Print JSON (samples, rate_hz, dropped, malformed, status, ...)");
  cmd->add_option("--profile", args->profile, "Device profile to use (name or .json file)");
  cmd->add_option("--profiles", args->profile_dir, "Directory of device profiles (*.json)");
  cmd->add_option("--sim-rate", args->sim_rate_hz, "Output data rate of the simulator (Hz)")
      ->capture_default_str();
  cmd->add_option("--sim-speed", args->sim_speed,
                  "Run the simulator this many times faster than real time (its timestamps "
                  "unchanged: a 60 s tour at 30 takes 2 s); 1 to 1000")
      ->capture_default_str();
  cmd->add_option("--sim-pose-error", args->sim_pose_error_mg,
                  "Per-hold model error of the simulator, mg rms per axis (a MEMS part: 2; 0: "
                  "the ideal model)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 50.0));
  cmd->add_option("--sim-noise-correlation", args->sim_noise_correlation_s,
                  "Correlation time of the simulator's AR(1) noise, s (hand-held: 0.1; 0: white)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_flag("--fast", args->fast, "Replay a recording as fast as possible");
  cmd->callback([args, &run] { run = [args] { return runStream(*args); }; });
}

}  // namespace icocal::cli
