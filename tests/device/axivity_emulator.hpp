// An emulated Axivity AX3 or AX6 on a real pseudo-terminal, for the tests: answers ID, RATE,
// TIME, SAMPLE 1, SAMPLE 3, STREAM and ANNOTATEnn[=…] as the openmovement documentation describes,
// keeps its rate code and 448 characters of metadata, streams `Ax,Ay,Az[,Gx,Gy,Gz]` preview
// lines at a jittery 40–120 Hz following a scripted orientation path (the simulator's tour
// through the 12 targets, in wall time), and records every command it received. The port
// the source opens is a symbolic link to the pty, so that an unplug (the pty closes) and a
// replug (a new pty behind the same link) look like a CDC device leaving and coming back.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/capture/simulator.hpp"
#include "core/model/model.hpp"

namespace icocal::testing {

struct AxivityEmulatorOptions {
  bool ax6 = false;
  std::string device_id = "40123";
  std::string serial;         ///< USB serial; empty: "CWA" / "AX6" + device_id
  int rate_code = 138;        ///< what the device is set to before icocal (100 Hz ±4 g)
  int gyro_range_dps = 2000;  ///< AX6
  std::string metadata;       ///< initial metadata (padded to 448 with spaces)
  /// The device's temperature, its `SAMPLE 3` answer `$TEMP=raw,tenths,0.1dC` (raw as the AX3's
  /// sensor, °C = raw · 75 / 256 − 50); NaN: the command is not known (older firmware).
  double temperature_c = 23.6;
  Calibration truth;          ///< the sensor's true calibration (A = S (V + O))
  double white_noise_g = 0.003;
  double correlated_noise_g = 0.0015;  ///< AR(1), coefficient 0.9 per line
  double pose_error_g = 0.002;         ///< per-hold model error, each axis (1–3 mg)
  TourOptions tour;                    ///< rate_hz is overridden (the path is evaluated finely)
  double min_rate_hz = 40.0, max_rate_hz = 120.0;
  std::uint64_t seed = 7;
  /// When set, every preview line carries these counts instead of following the tour.
  std::optional<std::array<int, 6>> fixed_counts;
  /// Serve the master side of a pty that another owns instead of opening one: umockdev's
  /// emulated /dev/ttyACM0 (umockdev_testbed_get_dev_fd), the device node given as `port`.
  /// That fd is never closed here, so unplug() and replug() do nothing.
  int adopt_master_fd = -1;
  std::string adopt_port;
};

class AxivityEmulator {
 public:
  explicit AxivityEmulator(AxivityEmulatorOptions options);
  ~AxivityEmulator();
  AxivityEmulator(const AxivityEmulator&) = delete;
  AxivityEmulator& operator=(const AxivityEmulator&) = delete;

  /// The port to open (a symbolic link to the current pty).
  const std::string& port() const { return link_; }
  /// The pty behind it now.
  std::string ptyName() const;
  /// Closes the pty (the source sees a hang-up); the link dangles.
  void unplug();
  /// A new pty behind the same link, same device state.
  void replug();

  std::vector<std::string> commands() const;
  bool received(const std::string& prefix) const;  ///< any command starting so (case-blind)
  int rateCode() const;
  std::string metadata() const;  ///< the 448 characters
  void setMetadata(std::string text);
  bool streaming() const { return streaming_.load(); }
  std::uint64_t linesStreamed() const { return lines_.load(); }
  /// Set once the tour has played its last hold.
  bool tourDone() const { return tour_done_.load(); }
  const AxivityEmulatorOptions& options() const { return options_; }

 private:
  void openPty();
  void closePty();
  void run(std::stop_token stop);
  void handle(const std::string& line);
  void reply(const std::string& text);

  AxivityEmulatorOptions options_;
  std::string dir_, link_;
  mutable std::mutex mutex_;
  int master_ = -1, slave_ = -1;
  std::string pty_name_;
  std::vector<std::string> commands_;
  int rate_code_ = 0;
  std::string metadata_;
  std::atomic<bool> streaming_{false}, tour_done_{false};
  std::atomic<std::uint64_t> lines_{0};
  std::string input_;
  std::jthread thread_;
};

}  // namespace icocal::testing
