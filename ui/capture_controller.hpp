// Connects the sample stream (a device source, or the fast-forwarded demo tour) to the
// capture session on the UI thread, carries out the panels' requests, and turns the
// session's snapshot into what the views draw. Source reader threads only fill their ring
// buffer; everything here runs on the UI thread, once per frame. No GL or ImGui in here, so
// the capture flow is tested without a window.
#pragma once

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"
#include "core/model/result.hpp"
#include "ui/app.hpp"
#include "ui/app_state.hpp"

namespace icocal {
class ImuSource;
class CsvRecorder;
}  // namespace icocal

namespace icocal::ui {

/// The capture flow of the app.
class CaptureController {
 public:
  /// Samples fed per frame by the demo tour: 0.5 s of the 100 Hz stream when headless.
  static constexpr int kDemoSamplesPerFrameHeadless = 50;
  /// …and 8 (about 5× real time at 60 frames/s) when a person watches.
  static constexpr int kDemoSamplesPerFrameInteractive = 8;

  CaptureController(const AppOptions& options, AppState& state);
  ~CaptureController();
  CaptureController(const CaptureController&) = delete;
  CaptureController& operator=(const CaptureController&) = delete;

  /// Reopens the journal (after a crash, the session continues) and opens the start-up
  /// source: the demo tour, --source, the first device found, or the simulator.
  Status start(AppState& state);
  /// Drains new samples into the session and refreshes the state (once per frame).
  void update(AppState& state);
  /// Carries out state.requests (then clears them).
  void apply(AppState& state);
  /// Cheap check while idle (devices plugged or unplugged, status changes, notices that
  /// expire); true when a redraw is needed.
  bool poll(AppState& state);
  /// Samples are arriving: the app draws continuously.
  bool streaming() const;
  /// The demo tour has played to its end and its samples are all fed.
  bool demoFinished() const;
  /// The session (for tests).
  Session& session() { return session_; }

 private:
  void carryOut(const Request& r, AppState& state);
  Status connect(const std::string& spec, AppState& state);
  void disconnect(AppState& state);
  void useDevice(const SensorIdentity& device, AppState& state);
  void feed(const Sample* samples, std::size_t count, AppState& state);
  void refresh(AppState& state);
  void refreshDeviceStatus(AppState& state);
  void refreshSources(AppState& state);
  Status exportTo(const std::string& path, ExportFormat format, AppState& state);

  AppOptions options_;
  Session session_;
  std::string journal_path_;  ///< "" when not journaling
  std::unique_ptr<SimulatedTour> demo_;
  bool demo_done_ = false;
  int demo_samples_per_frame_ = kDemoSamplesPerFrameInteractive;
  std::unique_ptr<ImuSource> source_;
  std::unique_ptr<CsvRecorder> recorder_;
  std::vector<Sample> buffer_;
  std::deque<std::pair<double, Vec3>> trail_;  ///< (stream time, live direction)
  double trail_last_t_ = -1e300;
  std::deque<Sample> recent_raw_;  ///< last samples, for the loaded calibration's live |a|
  std::uint64_t last_revision_ = ~std::uint64_t{0};
  std::chrono::steady_clock::time_point rate_start_ = std::chrono::steady_clock::now();
  std::uint64_t rate_samples_ = 0;
  std::chrono::steady_clock::time_point last_enumeration_{};
  std::string last_status_;
};

/// "device_serial_YYYY-MM-DD" from a device identity and a date, safe as a file name.
std::string defaultExportStem(const SensorIdentity& device, const std::string& date_iso);

}  // namespace icocal::ui
