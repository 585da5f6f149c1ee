// Connects the sample stream (a device source, or the fast-forwarded demo tour) to the
// capture session on the UI thread, carries out the panels' requests, and turns the
// session's snapshot into what the views draw. The concerns are units of their own:
// ui/control/source_link.hpp (connecting, the device list, recording),
// ui/control/session_keeper.hpp (the session and its journal), ui/control/export_actions.hpp
// (export and load), ui/control/demo_mode.hpp (the demo tour). Everything here runs on the UI
// thread, once per frame. No GL or ImGui in here, so the capture flow is tested without a window.
#pragma once

#include <chrono>
#include <deque>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "core/capture/session.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_options.hpp"
#include "ui/control/app_state.hpp"
#include "ui/control/demo_mode.hpp"
#include "ui/control/export_actions.hpp"
#include "ui/control/recording_start.hpp"
#include "ui/control/session_keeper.hpp"
#include "ui/control/source_link.hpp"
#include "ui/desktop/file_dialog.hpp"
#include "ui/scene/held_sensor.hpp"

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
  void carryOut(const Request& r, AppState& state);
  void carryOutSession(const Request& r, AppState& state);
  Status connect(const std::string& spec, AppState& state, bool confirmed = false);
  void useDevice(const SensorIdentity& device, AppState& state);
  void feed(std::span<const Sample> samples);
  void refresh(AppState& state);
  void refreshSources(AppState& state);
  void moveHand(AppState& state);
  void exportTo(const std::string& path, ExportFormat format, AppState& state);
  void load(const std::string& path, AppState& state);
  void browse(const DialogRequest& request, Action then, int index, AppState& state);
  void pollDialog(AppState& state);
  void pollRecording(AppState& state);
  void writeToDevice(const Request& r, AppState& state);
  void pollDeviceWrite(AppState& state);
  /// Asks before `then` sets a session with poses aside: true when it asked (there are poses).
  bool askBeforeSettingAside(const std::string& title, const std::string& yes, const Request& then,
                             const char* verb, AppState& state);

  AppOptions options_;
  SessionKeeper keeper_;
  SourceLink link_;
  std::unique_ptr<DemoTour> demo_;
  HeldSensor hand_;  ///< the simulator in the user's hand (when the source is the simulator)
  Eigen::Quaterniond press_pose_ = Eigen::Quaterniond::Identity();  ///< hand at drag start
  bool dragging_ = false;
  FileDialog dialog_;
  RecordingStart recording_;              ///< "Start from a recording", read beside the UI thread
  Action dialog_then_ = Action::kExport;  ///< what the dialog's answer is for…
  int dialog_index_ = -1;                 ///< …and its argument
  bool touring_ = false;  ///< the simulator plays its demo tour instead of being held
  std::vector<Sample> buffer_;
  std::deque<std::pair<double, Vec3>> trail_;  ///< (stream time, live direction)
  double trail_last_t_ = -1e300;
  std::deque<Sample> recent_raw_;  ///< last samples, for the loaded calibration's live |a|
  std::uint64_t last_revision_ = ~std::uint64_t{0};
  GravityChoice gravity_choice_;  // the settings' choice state.gravity was made from
  bool gravity_known_ = false;
  std::chrono::steady_clock::time_point last_enumeration_{};
  std::future<Result<std::string>> device_write_;  ///< Write to device, beside the UI thread
  std::string device_write_spec_;                  ///< the device written to, reconnected after
};

}  // namespace icocal::ui
