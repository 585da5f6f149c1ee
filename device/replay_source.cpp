// The `replay:FILE` source: a recording (core/files/recording.hpp) played at its own pace, scaled,
// or as fast as possible. Device identity and units come from the `# key: value` header
// comments that `record` writes (device/recorder.hpp), or from a wearable's own file (.cwa,
// .gt3x, GENEActiv .bin: any format RecordingReader opens, in g); otherwise they are unknown.
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <thread>

#include "core/files/recording.hpp"
#include "device/factories.hpp"
#include "device/recorder.hpp"

namespace icocal::detail {
namespace {

class ReplaySource final : public ImuSource {
 public:
  ReplaySource(std::string path, const SourceOptions& options)
      : ImuSource(options), path_(std::move(path)) {
    info_.transport = Transport::Replay;
    info_.path = path_;
    info_.name = "recording " + path_;
    info_.units = "as recorded";
  }
  ~ReplaySource() override { stop(); }

  Status open() override {
    auto reader = RecordingReader::open(path_);
    if (!reader) {
      setStatus(ConnectionStatus::Closed, reader.error().message);
      return reader.error();
    }
    reader_.emplace(std::move(reader).value());
    std::ifstream in(path_);
    RecordingHeader header = readRecordingHeader(in);
    const RecordingInfo& recorded = reader_->info();
    if (!header.found && recorded.format != RecordingFormat::kCsv) {
      // A wearable's own file (.cwa, .gt3x, GENEActiv .bin): its reader gives g and says what
      // the device was.
      info_.name = (recorded.device.empty() ? std::string("recording") : recorded.device) +
                   (recorded.serial.empty() ? "" : " " + recorded.serial) + " (replay of " + path_ +
                   ")";
      info_.serial = recorded.serial;
      info_.units = "g";
      info_.input = recorded.units;
      info_.input.range_g = recorded.range_g;
      if (std::isfinite(recorded.rate_hz)) info_.rate_hz = recorded.rate_hz;
    }
    if (header.found) {
      const Transport replayed = info_.transport;
      info_ = header.info;
      info_.transport = replayed;
      info_.path = path_;
      info_.name = header.info.name + " (replay of " + path_ + ")";
    }
    setStatus(ConnectionStatus::Open);
    return Ok{};
  }

 protected:
  void readerLoop(std::stop_token stop) override {
    using Clock = std::chrono::steady_clock;
    const double speed = options_.replay_speed;
    const bool paced = speed > 0.0;
    const bool has_time = reader_->csv() == nullptr || reader_->layout().time_column >= 0 ||
                          std::isfinite(reader_->layout().row_rate_hz);
    const double row_dt = 1.0 / (info_.rate_hz > 0.0 ? info_.rate_hz : 100.0);
    const auto started = Clock::now();
    std::optional<double> first_t;
    std::size_t rows = 0;
    std::size_t malformed_seen = reader_->malformedCount();
    Sample s;
    while (!stop.stop_requested()) {
      if (!reader_->next(s)) {
        countMalformedSince(malformed_seen);
        if (reader_->readError()) {
          setStatus(ConnectionStatus::Failed, reader_->readError()->message);
        } else {
          setStatus(ConnectionStatus::Ended, "end of recording " + path_);
        }
        return;
      }
      countMalformedSince(malformed_seen);
      if (paced) {
        // Release each sample when its time (relative to the first) has come, / speed.
        const double rel =
            has_time ? (first_t ? s.t - *first_t : 0.0) : static_cast<double>(rows) * row_dt;
        if (!first_t) first_t = s.t;
        const auto due = started + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(rel / speed));
        while (Clock::now() < due && !stop.stop_requested()) {
          const auto wait = due - Clock::now();
          std::this_thread::sleep_for(
              std::min<Clock::duration>(wait, std::chrono::milliseconds(20)));
        }
        if (stop.stop_requested()) return;
      }
      ++rows;
      if (!paced) waitForRoom(stop);
      if (s.afterGap()) countGap(1);
      publish(s);
    }
  }

 private:
  void countMalformedSince(std::size_t& seen) {
    while (seen < reader_->malformedCount()) {
      countMalformed();
      ++seen;
    }
  }

  std::string path_;
  std::optional<RecordingReader> reader_;
};

}  // namespace

std::unique_ptr<ImuSource> makeReplaySource(const std::string& path, const SourceOptions& options) {
  return std::make_unique<ReplaySource>(path, options);
}

}  // namespace icocal::detail
