// The connected sample source of the app: opening and closing it, draining its ring buffer,
// its status for the Device panel, the list of sources that can be opened, and recording the
// stream to CSV. One unit so that everything about "which device" lives in one place; the
// session and the export know nothing of it. UI thread only (the source's reader thread only
// fills its ring buffer).
#pragma once

#include <chrono>
#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/capture/sensor.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_state.hpp"

namespace icocal {
class ImuSource;
class CsvRecorder;
class SimulatorControl;
}  // namespace icocal

namespace icocal::ui {

class SourceLink {
 public:
  /// `profile`: forced on the devices opened (empty: by their ids); a simulator opened gets
  /// this per-hold model error (g rms) and noise correlation time (s).
  /// `sim_speed`: a simulator's stream time runs this many times faster than the clock (tests).
  SourceLink(std::string profile, double sim_pose_error_g, double sim_noise_correlation_s,
             double sim_speed = 1.0);
  ~SourceLink();
  SourceLink(const SourceLink&) = delete;
  SourceLink& operator=(const SourceLink&) = delete;

  /// Opens and starts `spec`, then closes the one open before. A spec that cannot be opened
  /// leaves the connected device as it was (it is closed and reopened only when the new one
  /// could not open beside it, e.g. the same port by another name). A simulator opens held
  /// still, flat on the desk, for the user to turn (ui/scene/held_sensor.hpp).
  Status connect(const std::string& spec, AppState& state);
  /// Closes the source (and the recording); the Device panel shows "not connected".
  void disconnect(AppState& state);
  bool connected() const { return source_ != nullptr; }
  /// The identity of the open source (call only when connected()).
  SensorIdentity identity() const;

  /// Reads what arrived since the last call into `buffer` (several rounds when it is full),
  /// passing each batch to `sink`, and records it when recording. Returns the samples read.
  template <class Sink>
  std::size_t drain(std::vector<Sample>& buffer, AppState& state, Sink&& sink) {
    std::size_t total = 0;
    for (int round = 0; round < 16; ++round) {  // at most 16 × buffer samples a frame
      const std::size_t n = readInto(buffer);
      if (n > 0) {
        sink(std::span<const Sample>(buffer.data(), n));
        record(std::span<const Sample>(buffer.data(), n), state);
      }
      total += n;
      if (n < buffer.size()) break;
    }
    rate_samples_ += total;
    return total;
  }

  /// Copies the source's counters and status into state.device.
  void refreshStatus(AppState& state);
  /// Fills state.sources with everything that can be opened now (on this thread).
  void refreshSources(AppState& state);
  /// Starts listing what can be opened beside the UI thread (listing opens ports and asks an
  /// Axivity four questions), unless a listing is under way.
  void startListing();
  /// Puts a finished listing into state.sources; true when there was one.
  bool collectListing(AppState& state);
  /// Waits for a listing under way (before a port is opened: the listing may hold it).
  void waitForListing();
  /// True when the source's status changed since the last call (for the idle loop).
  bool statusChanged();
  /// Samples are arriving.
  bool streaming() const;
  /// The simulator's controls, or nullptr when the source is not the simulator.
  SimulatorControl* simulator();

  Status startRecording(const std::string& path, AppState& state);
  Status stopRecording(AppState& state);

 private:
  std::size_t readInto(std::vector<Sample>& buffer);
  void useChoices(std::vector<SourceChoice> choices, AppState& state);
  void record(std::span<const Sample> samples, AppState& state);

  std::string profile_;
  double sim_pose_error_g_;
  double sim_noise_correlation_s_;
  double sim_speed_;
  std::unique_ptr<ImuSource> source_;
  std::unique_ptr<CsvRecorder> recorder_;
  std::chrono::steady_clock::time_point rate_start_ = std::chrono::steady_clock::now();
  std::uint64_t rate_samples_ = 0;
  std::string last_status_;
  std::map<std::string, SourceChoice> axivity_answers_;  ///< spec → what it said when listed
  std::future<std::vector<SourceChoice>> listing_;       ///< a listing beside the UI thread
};

}  // namespace icocal::ui
