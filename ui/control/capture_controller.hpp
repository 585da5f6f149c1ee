// Connects the sample stream (a device source, or the fast-forwarded demo tour) to the
// capture session on the UI thread, routes the panels' requests to the part that carries them
// out (capture_requests.cpp), and turns the session's snapshot into what the views draw. The
// concerns are units of their own: source_link.hpp (connecting, the device list, recording),
// simulator_hand.hpp (the simulator turned by hand), session_keeper.hpp (the session and its
// journal), export_actions.hpp (save and verify), device_write.hpp (Write to device),
// file_requests.hpp (file dialogs), recording_start.hpp (Start from a recording),
// live_view.hpp (the trail, the live |a|, gravity), demo_mode.hpp (the demo tour). Everything
// here runs on the UI thread, once per frame. No GL or ImGui in here, so the capture flow is
// tested without a window.
#pragma once

#include <chrono>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/capture/session.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_options.hpp"
#include "ui/control/app_state.hpp"
#include "ui/control/demo_mode.hpp"
#include "ui/control/device_write.hpp"
#include "ui/control/export_actions.hpp"
#include "ui/control/file_requests.hpp"
#include "ui/control/live_view.hpp"
#include "ui/control/recording_start.hpp"
#include "ui/control/session_keeper.hpp"
#include "ui/control/simulator_hand.hpp"
#include "ui/control/source_link.hpp"

namespace icocal::ui {

/// The capture flow of the app.
class CaptureController {
 public:
  static constexpr int kDemoSamplesPerFrameHeadless = DemoTour::kSamplesPerFrameHeadless;
  static constexpr int kDemoSamplesPerFrameInteractive = DemoTour::kSamplesPerFrameInteractive;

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
  Session& session() { return keeper_.session(); }

 private:
  // Requests, by concern (capture_requests.cpp); each returns whether the action was its own.
  void carryOut(const Request& r, AppState& state);
  bool carryOutPoses(const Request& r, AppState& state);
  bool carryOutView(const Request& r, AppState& state);
  bool carryOutSource(const Request& r, AppState& state);
  bool carryOutSessions(const Request& r, AppState& state);
  bool carryOutFiles(const Request& r, AppState& state);
  bool carryOutRecordingBase(const Request& r, AppState& state);
  void connectRequested(const Request& r, AppState& state);
  void openSession(const Request& r, AppState& state);
  /// Asks before `then` sets a session with poses aside: true when it asked (there are poses).
  bool askBeforeSettingAside(const std::string& title, const std::string& yes, const Request& then,
                             const char* verb, AppState& state);

  Status connect(const std::string& spec, AppState& state, bool confirmed = false);
  void useDevice(const SensorIdentity& device, AppState& state);
  void feed(std::span<const Sample> samples);
  void refresh(AppState& state);
  void refreshSources(AppState& state);
  void moveHand(AppState& state);

  AppOptions options_;
  SessionKeeper keeper_;
  SourceLink link_;
  std::unique_ptr<DemoTour> demo_;
  SimulatorHand hand_;  ///< the simulator in the user's hand (when the source is the simulator)
  FileRequests files_;
  RecordingStart recording_;  ///< "Start from a recording", read beside the UI thread
  DeviceWrite device_write_;  ///< Write to device, beside the UI thread
  LiveView live_;
  std::vector<Sample> buffer_;
  std::chrono::steady_clock::time_point last_enumeration_{};
};

}  // namespace icocal::ui
