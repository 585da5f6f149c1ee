// The `axivity:SERIAL` / `axivity:/dev/PORT` source: an Axivity AX3 or AX6 on its CDC serial
// port. Opens it (exclusively), checks ID, reads RATE, sets ±8 g 100 Hz, reads the temperature
// (SAMPLE 3), starts the preview STREAM and stamps each line with the host clock and that
// temperature; on stop, ends the stream with an empty
// line and restores the rate code it found. Never sends COMMIT or FORMAT (nothing here can).
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <mutex>

#include "core/capture/saturation.hpp"
#include "device/axivity.hpp"
#include "device/factories.hpp"

namespace icocal::detail {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

class AxivitySource final : public ImuSource, public axivity::LiveDevice {
 public:
  AxivitySource(std::string spec, const SourceOptions& options)
      : ImuSource(options), spec_(std::move(spec)) {
    info_.transport = Transport::Serial;
    info_.vid = axivity::kVid;
    info_.pid = axivity::kPid;
    info_.name = "Axivity device " + spec_;
    info_.units = "counts";
  }
  ~AxivitySource() override {
    stop();
    port_.close();
  }

  Status open() override {
    Status opened = connect(/*first=*/true);
    if (!opened) {
      port_.close();
      setStatus(ConnectionStatus::Closed, opened.error().message);
      return opened;
    }
    setStatus(ConnectionStatus::Open);
    return Ok{};
  }

  axivity::Identity deviceIdentity() const override { return identity_; }
  axivity::RateSetting rateFound() const override { return found_; }
  std::size_t readGyro(std::span<axivity::GyroSample> out) override {
    std::lock_guard lock(gyro_mutex_);
    std::size_t n = 0;
    while (n < out.size() && !gyro_.empty()) {
      out[n++] = gyro_.front();
      gyro_.pop_front();
    }
    return n;
  }

 protected:
  Status beginStreaming() override {
    started_ = Clock::now();
    gap_pending_ = false;
    return startStream();
  }

  void endStreaming() override {
    if (!port_.isOpen()) {
      if (rate_changed_) {
        setStatus(status(),
                  "the device went away before its rate code could be restored: it "
                  "may still be set to " +
                      std::to_string(axivity::kCalibrationRateCode) + " instead of " +
                      std::to_string(found_.code) +
                      "; reconnect it and set it up again with its own software");
      }
      return;
    }
    (void)port_.send("");  // any line ends the preview stream
    port_.drain(60ms);
    if (rate_changed_) {
      Status restored = port_.setRate(found_.code);
      if (!restored) {
        setStatus(status(), "could not restore the device's rate code " +
                                std::to_string(found_.code) + ": " + restored.error().message);
        return;
      }
      rate_changed_ = false;
    }
  }

  void readerLoop(std::stop_token stop) override {
    while (!stop.stop_requested()) {
      if (!port_.isOpen()) {
        reconnect(stop);
        continue;
      }
      auto line = port_.readLine(50ms);
      if (!line) {
        if (port_.hungUp()) hangUp();
        continue;
      }
      if (line->empty()) continue;
      std::array<int, 6> v{};
      int count = 0;
      if (!axivity::parsePreviewLine(*line, v, count)) {
        if (line->find('=') == std::string::npos) countMalformed();  // answers are not losses
        continue;
      }
      const bool ax6 = identity_.ax6();
      if ((ax6 && count != 6) || (!ax6 && count != 3)) {
        countMalformed();
        continue;
      }
      Sample s;
      s.t = std::chrono::duration<double>(Clock::now() - started_).count();
      for (std::size_t i = 0; i < 3; ++i) s.axes[i] = v[i];
      s.temperature = temperature_c_;
      // The rule of core/capture/saturation.hpp: the AX3's ceiling at ±8 g is 2047 counts
      // (7.996 g), the AX6's 32767 (7.9998 g), both within one count of full scale.
      if (readingSaturated(s, info_.input)) s.flags |= kSampleSaturated;
      if (gap_pending_) {  // the first line after a reconnect follows the outage
        s.flags |= kSampleSequenceGap;
        gap_pending_ = false;
      }
      if (ax6) {
        axivity::GyroSample g;
        g.t = s.t;
        const double scale = gyroRange() / 32768.0;
        for (std::size_t i = 0; i < 3; ++i) g.dps[i] = v[3 + i] * scale;
        std::lock_guard lock(gyro_mutex_);
        if (gyro_.size() >= 4096) gyro_.pop_front();
        gyro_.push_back(g);
      }
      publish(s);
    }
  }

 private:
  double gyroRange() const { return found_.gyro_range_dps.value_or(2000); }

  Status connect(bool first) {
    auto path = axivity::resolvePort(spec_);
    if (!path) return path.error();
    auto port = axivity::Port::open(*path);
    if (!port) return port.error();
    port_ = std::move(port).value();
    // A stream left running (icocal stopped without ending it) ends at the first line.
    (void)port_.send("");
    port_.drain(40ms);
    auto id = port_.identity();
    if (!id) return id.error();
    if (id->type != "CWA" && id->type != "AX6") {
      return Error{"the device on '" + *path + "' answered ID=" + id->type +
                   ",…, which is not an Axivity AX3 (CWA) or AX6: use serial:" + *path +
                   " for another kind of device"};
    }
    if (!first && id->device_id != identity_.device_id) {
      return Error{"a different Axivity device (id " + id->device_id + ") is on '" + *path + "'"};
    }
    if (first) {
      auto rate = port_.rate();
      if (!rate) return rate.error();
      identity_ = *id;
      found_ = *rate;
      const bool ax6 = id->ax6();
      info_.path = *path;
      // The USB serial number as sysfs has it (the spec may differ in case, or be empty),
      // else the type and device id, as the serial number reads on an AX3/AX6.
      info_.serial = (ax6 ? "AX6" : "CWA") + id->device_id;
      if (spec_.empty() || spec_.front() != '/') {
        for (const axivity::FoundDevice& d : axivity::findDevices())
          if (d.tty == *path) info_.serial = d.serial;
      }
      info_.name = std::string("Axivity ") + (ax6 ? "AX6" : "AX3") + " " + info_.serial +
                   " (hardware " + id->hardware + ", firmware " + id->firmware + ")";
      info_.profile = ax6 ? "axivity-ax6" : "axivity-ax3";
      info_.input.sensitivity = ax6 ? axivity::kAx6CountsPerG : axivity::kAx3CountsPerG;
      info_.input.zero = Vec3::Zero();
      info_.input.range_g = axivity::rateRangeG(axivity::kCalibrationRateCode);
      info_.rate_hz = axivity::rateFrequencyHz(axivity::kCalibrationRateCode);
    }
    return Ok{};
  }

  // `SAMPLE 3` between preview runs (the stream is off): every sample of the next run carries
  // it. A device that does not answer leaves the samples without one (NaN), never a guess.
  void readTemperature() {
    auto t = port_.temperature();
    temperature_c_ = t ? static_cast<float>(t->celsius) : NAN;
  }

  Status startStream() {
    readTemperature();
    if (found_.code != axivity::kCalibrationRateCode || rate_changed_) {
      Status set = port_.setRate(axivity::kCalibrationRateCode);
      if (!set) return set;
      rate_changed_ = true;
    }
    return port_.send("STREAM");
  }

  void hangUp() {
    port_.close();
    setStatus(ConnectionStatus::Disconnected,
              "Axivity device " + info_.serial + " on '" + info_.path +
                  "' went away (unplugged?); waiting for it to come back");
  }

  void reconnect(const std::stop_token& stop) {
    if (!waitForRescan(stop)) return;
    Status c = connect(/*first=*/false);
    if (c && startStream()) {
      // Lines are stamped by the host clock, so the outage shows as a jump in t; the first
      // line after it also carries the gap flag, as the HID and USB sources do.
      gap_pending_ = true;
      countReconnect();
      setStatus(ConnectionStatus::Streaming);
    } else {
      port_.close();
    }
  }

  std::string spec_;
  axivity::Port port_;
  axivity::Identity identity_;
  axivity::RateSetting found_;
  bool rate_changed_ = false;
  bool gap_pending_ = false;  ///< reader thread (and beginStreaming, before it starts)
  /// The device's temperature at the start of this preview run (°C), NaN when unknown.
  std::atomic<float> temperature_c_{NAN};
  Clock::time_point started_ = Clock::now();
  std::mutex gyro_mutex_;
  std::deque<axivity::GyroSample> gyro_;
};

}  // namespace

std::unique_ptr<ImuSource> makeAxivitySource(const std::string& spec,
                                             const SourceOptions& options) {
  return std::make_unique<AxivitySource>(spec, options);
}

}  // namespace icocal::detail
