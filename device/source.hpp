// Sources of accelerometer samples: the simulator, recordings, and HID, USB and serial
// μ-IMUs behind one interface. Each open source runs one reader thread that fills a
// single-producer single-consumer ring buffer; the session drains it with read().
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <stop_token>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "core/capture/sample.hpp"
#include "core/capture/sensor.hpp"
#include "core/capture/simulator.hpp"
#include "core/model/result.hpp"
#include "device/ring_buffer.hpp"

namespace icocal {

/// How a source reaches its samples.
enum class Transport { Sim, Replay, Hid, Usb, Serial };

/// Lower-case name of a transport as used in specs and files: "sim", "replay", "hid", ...
const char* transportName(Transport transport);

/// Connection state of a source, for the UI to show.
enum class ConnectionStatus {
  Closed,        ///< not opened yet, or opening failed (see statusMessage())
  Open,          ///< opened, not streaming
  Streaming,     ///< reader thread running, samples arriving
  Disconnected,  ///< the device went away in mid-stream; the source reopens it when it returns
  Ended,         ///< a finite source (a recording, a tour) has delivered all its samples
  Failed,        ///< an unrecoverable error stopped the reader (see statusMessage())
};

/// Lower-case name of a status: "closed", "open", "streaming", "disconnected", "ended", "failed".
const char* statusName(ConnectionStatus status);

/// What a source is and how its raw axes map to g.
struct DeviceInfo {
  Transport transport = Transport::Sim;
  std::string name;              ///< human-readable device name
  std::uint16_t vid = 0;         ///< USB vendor id (0 when not a USB device)
  std::uint16_t pid = 0;         ///< USB product id
  std::string serial;            ///< serial number, empty when unknown
  std::string path;              ///< hidraw node, USB bus-port, tty, recording file; empty for sim
  std::string profile;           ///< name of the device profile used, empty when none
  std::string units = "counts";  ///< what the raw axes are in
  double rate_hz = 100.0;        ///< nominal output data rate
  InputUnits input;              ///< nominal sensitivity (units per g), zero (units), range (g)
  double noise_g = 0.0;          ///< white noise per axis at rate_hz (g rms), 0 when unknown
  double pose_error_g = NAN;     ///< per-pose model error (g), from the profile; NaN unknown

  /// The identity the calibration file and the session record.
  SensorIdentity identity() const;
};

/// Running counts of a source. dropped_gap + dropped_full + malformed are all losses.
struct SourceCounters {
  std::uint64_t samples = 0;       ///< samples written to the ring buffer
  std::uint64_t dropped_gap = 0;   ///< samples the device sent that never arrived (sequence gaps)
  std::uint64_t dropped_full = 0;  ///< samples discarded because the ring buffer was full
  std::uint64_t malformed = 0;     ///< reports or lines that could not be parsed
  std::uint64_t reconnects = 0;    ///< times the device was reopened after a disconnect
};

/// Options shared by all sources; each source uses the ones that concern it.
struct SourceOptions {
  std::size_t ring_capacity = 1u << 16;  ///< samples the ring buffer holds (rounded up to 2^k)
  double replay_speed = 1.0;   ///< replay: 1 = the recording's own pace, 0 = as fast as possible
  double sim_rate_hz = 100.0;  ///< sim: output data rate
  /// sim: how many times faster than real time samples come (their timestamps unchanged:
  /// a 60 s tour at 30 comes in 2 s and reads as 60 s). 1: real time.
  double sim_speed = 1.0;
  bool sim_tour = true;          ///< sim: play the scripted tour (else hold the set orientation)
  TourOptions sim_tour_options;  ///< sim: tour parameters (rate_hz and seed are overridden)
  double sim_dropout_probability = 0.0;  ///< sim: chance a sample is lost
  /// sim: per-hold model error (g rms per axis), a fixed bias redrawn at each new hold: each
  /// hold of the tour, and by hand each time gravity's direction in the body has turned more
  /// than kSimNewHoldDeg from where the current one was drawn. Realistic by default (a MEMS
  /// part, SimulatedSensor::kMemsPoseErrorG = 2 mg); 0: the ideal model.
  double sim_pose_error_g = SimulatedSensor::kMemsPoseErrorG;
  /// sim: correlation time of the noise (s), AR(1) at the same rms (SensorNoise). Realistic by
  /// default (a hand-held hold, SimulatedSensor::kMemsNoiseCorrelationS = 0.1 s); 0: white.
  double sim_noise_correlation_s = SimulatedSensor::kMemsNoiseCorrelationS;
  std::string profile_dir;  ///< where device profiles are; empty: ICOCAL_PROFILE_DIR or built-in
  std::string profile;      ///< force this profile (name or file) instead of matching VID/PID
  /// hid, usb, serial: how often an unplugged device is looked for (a USB device is also
  /// reopened as soon as libusb reports its arrival, where libusb has hot-plug events).
  std::chrono::milliseconds rescan_interval{250};
};

/// The `sim` source held by hand: a turn of gravity's direction in the body by more than this
/// (degrees) from where the current hold's model error was drawn starts a new hold, with a new
/// error. More than a hand's tremor (~0.1°, ui/scene/held_sensor.hpp) and two 1° key steps, far
/// less than the angle between neighbouring targets (63.4°). Turns about the vertical change
/// nothing an accelerometer feels and do not count.
inline constexpr double kSimNewHoldDeg = 3.0;

/// Controls of the simulated sensor, for the GUI to drag the virtual device.
class SimulatorControl {
 public:
  virtual ~SimulatorControl() = default;
  /// Holds the body at this orientation (body→world, world z up); stops a running tour.
  virtual void setOrientation(const Eigen::Quaterniond& body_to_world) = 0;
  /// Plays a scripted tour from now on (rate and seed come from the source).
  virtual void playTour(const TourOptions& options) = 0;
  /// True orientation at the last sample produced.
  virtual Eigen::Quaterniond orientation() const = 0;
  /// Target held by the tour at the last sample, or kFreePose (also when set by hand).
  virtual int currentTarget() const = 0;
  /// The simulated sensor, with its true calibration.
  virtual SimulatedSensor sensor() const = 0;
};

/// A source of samples. open() then start(); read() from one consumer thread; stop().
/// start() and stop() may be called from any thread, also at once (they are serialised); the
/// accessors too; open() before start() from one thread; read() from one thread only.
/// Every derived class's destructor calls stop() first, so that the reader thread never runs
/// on members already destroyed (the base aborts, naming the mistake, if one did not).
class ImuSource {
 public:
  explicit ImuSource(const SourceOptions& options);
  virtual ~ImuSource();
  ImuSource(const ImuSource&) = delete;
  ImuSource& operator=(const ImuSource&) = delete;

  /// Connects to the device and fills info(). The error says what was wrong and what to do.
  virtual Status open() = 0;
  /// Sends the start command (if any) and launches the reader thread.
  Status start();
  /// Stops the reader thread and sends the stop command (if any). Samples already in the
  /// ring buffer stay readable.
  void stop();

  /// Moves up to out.size() samples, oldest first, out of the ring buffer; returns the count.
  std::size_t read(std::span<Sample> out) { return ring_.pop(out); }

  /// Device identity and nominal units (valid after a successful open()).
  const DeviceInfo& info() const { return info_; }
  /// Current counters; dropped_full is counted by the ring buffer.
  SourceCounters counters() const;
  /// Current connection status.
  ConnectionStatus status() const { return status_.load(std::memory_order_acquire); }
  /// Human-readable detail of the status (the last error, or "" when all is well).
  std::string statusMessage() const;
  /// Simulator controls, or nullptr for a real device.
  virtual SimulatorControl* simulator() { return nullptr; }

 protected:
  /// Called by start() on the caller's thread before the reader thread runs (start command).
  virtual Status beginStreaming() { return Ok{}; }
  /// The reader thread body: runs until stop is requested or the source ends/fails.
  virtual void readerLoop(std::stop_token stop) = 0;
  /// Called by stop() after the reader thread has joined (stop command, release).
  virtual void endStreaming() {}

  /// Writes one sample into the ring buffer (reader thread only).
  void publish(const Sample& sample) {
    ring_.push(sample);
    samples_.fetch_add(1, std::memory_order_relaxed);
  }
  /// Sets the status and its message.
  void setStatus(ConnectionStatus status, std::string message = {});
  /// Waits (reader thread) until the ring buffer has room or stop is requested: for sources
  /// that can wait, such as a replay as fast as possible, so that nothing is dropped.
  void waitForRoom(const std::stop_token& stop) const;
  /// Waits (reader thread) one SourceOptions::rescan_interval before an unplugged device is
  /// looked for again, or until stop is requested. False when stop was requested.
  bool waitForRescan(const std::stop_token& stop) const;
  void countGap(std::uint64_t lost) { dropped_gap_.fetch_add(lost, std::memory_order_relaxed); }
  void countMalformed() { malformed_.fetch_add(1, std::memory_order_relaxed); }
  void countReconnect() { reconnects_.fetch_add(1, std::memory_order_relaxed); }

  SourceOptions options_;
  DeviceInfo info_;

 private:
  SampleRing ring_;
  std::atomic<ConnectionStatus> status_{ConnectionStatus::Closed};
  mutable std::mutex message_mutex_;
  std::string message_;
  std::atomic<std::uint64_t> samples_{0}, dropped_gap_{0}, malformed_{0}, reconnects_{0};
  std::mutex control_mutex_;  // serialises start() and stop(): the jthread is not thread-safe
  std::jthread reader_;
};

struct ProfileSet;  // device/profile.hpp

/// One entry of enumerateSources(): a spec openSource() accepts and what it is.
struct SourceEntry {
  std::string spec;      ///< e.g. "sim", "hid:1209:a345:SN0001", "serial:/dev/ttyACM0"
  DeviceInfo info;       ///< what is known before opening
  bool matched = false;  ///< a device profile matched it (or it needs none)
  std::string note;      ///< e.g. "no permission: install assets/udev/70-icocal.rules"
};

/// Parses a spec and constructs its source without opening it. Specs: `sim`, `sim:SEED`,
/// `replay:FILE`, `hid:VID:PID[:SERIAL]`, `usb:VID:PID`, `serial:PORT[:BAUD]` (VID, PID hex).
Result<std::unique_ptr<ImuSource>> makeSource(std::string_view spec,
                                              const SourceOptions& options = {});

/// makeSource() then open(): a source ready to start(), or the reason it is not.
Result<std::unique_ptr<ImuSource>> openSource(std::string_view spec,
                                              const SourceOptions& options = {});

/// Everything that can be opened now: the simulator, then HID, USB and serial devices that
/// match a profile (and unmatched serial ports). Cheap enough to call every second or two.
std::vector<SourceEntry> enumerateSources(const SourceOptions& options = {});
/// The same, matched against profiles the caller has loaded already.
std::vector<SourceEntry> enumerateSources(const ProfileSet& profiles,
                                          const SourceOptions& options = {});

}  // namespace icocal
