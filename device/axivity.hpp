// Axivity AX3 and AX6 over USB: the text protocol of their CDC-ACM serial port (commands and
// `KEY=value` answers, the preview stream, the 448 characters of metadata), finding them in
// sysfs and the mount table, and the `axivity:` live source (device/axivity_source.cpp).
// Facts from the openmovement documentation (Docs/ax3/ax3-technical.md, omapi-settings.c);
// what icocal sends and never sends: docs/devices.md, "Axivity AX3 and AX6".
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/model.hpp"
#include "core/model/result.hpp"

namespace icocal::axivity {

inline constexpr std::uint16_t kVid = 0x04D8;  ///< USB vendor id of AX3 and AX6
inline constexpr std::uint16_t kPid = 0x0057;  ///< USB product id
/// The rate code icocal streams at: 100 Hz, ±8 g (64 + 10).
inline constexpr int kCalibrationRateCode = 74;
/// Preview counts per g: AX3 1/256 g, AX6 1/4096 g.
inline constexpr double kAx3CountsPerG = 256.0;
inline constexpr double kAx6CountsPerG = 4096.0;

/// Frequency of a rate code: 3200 / (1 << (15 − (code & 15))) Hz.
double rateFrequencyHz(int code);
/// Range of a rate code: 16 >> (code >> 6) g (0: ±16, 64: ±8, 128: ±4, 192: ±2).
int rateRangeG(int code);

/// `ID=<type>,<hardwareVer>,<firmwareVer>,<deviceId>`.
struct Identity {
  std::string type;  ///< "CWA" (AX3) or "AX6"
  std::string hardware, firmware, device_id;
  bool ax6() const { return type == "AX6"; }
};
/// `RATE=<code>,<frequency-hz>[,<gyro-range>]`.
struct RateSetting {
  int code = 0;
  double frequency_hz = 0.0;
  std::optional<int> gyro_range_dps;  ///< AX6 only
};
/// `$BATT=<raw>,<mV>,mV,<percent>,<charged>`.
struct Battery {
  int raw = 0, millivolts = 0, percent = 0;
  bool charged = false;
};

/// `$TEMP=<raw>,<tenths>,0.1dC`: the device's temperature (its answer to `SAMPLE 3`).
struct Temperature {
  int raw = 0;
  double celsius = 0.0;  ///< tenths / 10
};

Result<Identity> parseIdentity(std::string_view answer);
Result<Temperature> parseTemperature(std::string_view answer);
Result<RateSetting> parseRate(std::string_view answer);
Result<Battery> parseBattery(std::string_view answer);

/// One preview line: `Ax,Ay,Az` (AX3) or `Ax,Ay,Az,Gx,Gy,Gz` (AX6), in counts. False for any
/// other line (an answer, an echo, noise).
bool parsePreviewLine(std::string_view line, std::array<int, 6>& values, int& count);

/// The device's CDC serial port, opened exclusively: commands out, answers in. Not
/// thread-safe; the source uses it from one thread at a time.
class Port {
 public:
  Port() = default;
  ~Port();
  Port(Port&& other) noexcept;
  Port& operator=(Port&& other) noexcept;
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  /// Opens a tty (raw, non-blocking) and takes it for itself (flock, TIOCEXCL). Refused with
  /// the name of the program holding it when another one has it open and locked.
  static Result<Port> open(const std::string& path);
  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }
  void close();

  /// Writes a command line (CR LF before and after, as the vendor's API does).
  Status send(std::string_view command);
  /// Sends `command` and returns the first answer line that starts with `prefix`, skipping
  /// other lines (preview lines still in flight, echoes). An `ERROR` line is an error.
  Result<std::string> ask(std::string_view command, std::string_view prefix,
                          std::chrono::milliseconds timeout = std::chrono::milliseconds(1500));
  /// The next whole line (without CR LF), waiting at most `timeout`; nullopt on timeout.
  /// Sets hung_up() when the port went away.
  std::optional<std::string> readLine(std::chrono::milliseconds timeout);
  /// Discards what has arrived and not been read.
  void drain(std::chrono::milliseconds quiet);
  bool hungUp() const { return hung_up_; }

  Result<Identity> identity();
  Result<RateSetting> rate();
  /// `RATE <code>` and checks the answer carries it.
  Status setRate(int code);
  Result<std::string> clock();  ///< `TIME` → "YYYY-MM-DD,hh:mm:ss"
  Result<Battery> battery();    ///< `SAMPLE 1`
  Result<Temperature> temperature();  ///< `SAMPLE 3`
  /// The 448 characters of metadata (`ANNOTATE00` … `ANNOTATE13`), untrimmed.
  Result<std::string> readMetadata();
  /// Writes the 448 characters (padded with spaces), chunk by chunk, each answer checked.
  Status writeMetadata(std::string_view metadata);

 private:
  int fd_ = -1;
  std::string path_;
  std::string buffer_;
  bool hung_up_ = false;
};

/// A gyroscope reading of an AX6 preview line (°/s), at the host time of its sample.
struct GyroSample {
  double t = 0.0;
  std::array<double, 3> dps{0.0, 0.0, 0.0};
};

/// What only the `axivity:` source has beyond ImuSource: reach it with
/// dynamic_cast<axivity::LiveDevice*>(source).
class LiveDevice {
 public:
  virtual ~LiveDevice() = default;
  /// The ID answer at open.
  virtual Identity deviceIdentity() const = 0;
  /// The rate setting found at open, which stop() restores.
  virtual RateSetting rateFound() const = 0;
  /// Moves up to out.size() gyroscope readings (AX6 only), oldest first, out of a buffer of
  /// the last 4096; returns the count.
  virtual std::size_t readGyro(std::span<GyroSample> out) = 0;
};

/// An AX3/AX6 found in sysfs.
struct FoundDevice {
  std::string serial;       ///< USB serial number, "CWA…" or "AX6…"
  std::string sysfs_path;   ///< e.g. /sys/bus/usb/devices/1-2
  std::string tty;          ///< /dev/ttyACM0, empty when its CDC port is not bound
  std::string block;        ///< mass storage partition, e.g. /dev/sdb1; empty if none
  std::string mount_point;  ///< where that partition is mounted (mount table); empty if not
  std::string data_file;    ///< mount_point/CWA-DATA.CWA when it exists
  std::uint64_t data_size = 0;
  std::string recording_start;  ///< first data block's time, "YYYY-MM-DD hh:mm:ss" (device clock)
  std::string recording_end;    ///< last data block's time
  double recording_s = 0.0;     ///< end − start (s)
  bool recording_has_icocal_key = false;  ///< the file header's metadata carries _icocal
};

/// Start, end and length of a .cwa file from its header and first and last data blocks (the
/// fields documented in ax3-technical.md), for the device list; false when it is not one.
bool describeCwaFile(const std::string& path, FoundDevice& into);

/// Every AX3/AX6 under `sysfs_root` (/sys; umockdev redirects it in the tests) by its USB
/// ids, with its tty (interface's tty/ directory), its block device and, from the mount table
/// `mounts`, where that is mounted. Never guesses drive names. An empty `mounts` is
/// mountTablePath().
std::vector<FoundDevice> findDevices(const std::string& sysfs_root = "/sys",
                                     const std::string& mounts = "");

/// The mount table read for the drives: $ICOCAL_MOUNT_TABLE when set (a file in the same
/// format, for the tests and for a container whose drives are mounted elsewhere), else
/// /proc/self/mounts.
std::string mountTablePath();

/// What `icocal send` did on the device.
struct SendReport {
  Identity identity;
  std::string port;
  std::string before;  ///< the metadata found (trimmed)
  std::string after;   ///< the metadata written and read back (trimmed)
  std::string value;   ///< the _icocal value
};

/// Adds (or replaces) the `_icocal` key of the device's metadata with `calibration` dated
/// `date` (YYYYMMDD), keeping every other byte; refuses, writing nothing, when it would not
/// fit in 448 characters; then reads all 448 back and compares them with what was meant.
/// Sends only ID, ANNOTATEnn and ANNOTATEnn=…: never COMMIT, FORMAT or RATE.
Result<SendReport> sendCalibration(std::string_view spec, const Calibration& calibration,
                                   std::string_view date);

/// The serial port of `axivity:SPEC`: a path is taken as it is (after checking it exists); a
/// serial number is looked up in sysfs; an empty spec takes the only device connected.
Result<std::string> resolvePort(std::string_view spec);

}  // namespace icocal::axivity
