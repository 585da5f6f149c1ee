// Keyboard shortcuts: which key does what, kept apart from ImGui so it is testable and the
// help overlay lists the same table the app uses.
#pragma once

#include <optional>
#include <span>
#include <vector>

namespace icocal::ui {

/// Things a shortcut (or a button) asks the app to do.
enum class Action {
  kCapture,            ///< Space: capture the pose being held, at a target
  kCaptureFree,        ///< F: capture the pose being held as a free pose, wherever it is
  kUndo,               ///< Backspace (or Ctrl+Z): remove the last capture
  kToggleAutoCapture,  ///< A
  kResetView,          ///< R
  kSaveCalibration,    ///< Ctrl+S
  kToggleHelp,         ///< F1 or ?
  kQuit,               ///< Ctrl+Q
  // Requests from buttons (no key of their own).
  kConnect,             ///< open the source Request::text
  kDisconnect,          ///< close the source
  kRestartTour,         ///< simulator: play the 12-target demo tour
  kHoldSensor,          ///< simulator: stop the tour, the user holds the sensor
  kStartRecording,      ///< record the stream to Request::text
  kStopRecording,       ///< stop recording
  kRetake,              ///< remove the pose of target Request::index to take it again
  kClear,               ///< remove all poses
  kSetAutoCapture,      ///< Request::index 1 = on, 0 = off
  kExport,              ///< write Request::text in ExportFormat Request::index
  kLoadCalibration,     ///< read the calibration file Request::text
  kUnloadCalibration,   ///< forget the loaded calibration
  kFinishGuide,         ///< the first-run guide was read
  kNewSession,          ///< set the session aside, start an empty one (index 1: confirmed)
  kOpenSession,         ///< continue the session journal Request::text (index 1: confirmed)
  kListSessions,        ///< refresh AppState::recent_sessions
  kBrowseExport,        ///< the desktop's Save dialog for Request::text, format Request::index
  kBrowseLoad,          ///< the desktop's Open dialog for a calibration file to verify
  kBrowseSession,       ///< the desktop's Open dialog for a session journal
  kOpenFolder,          ///< show Request::text in the file manager
  kBrowseRecording,     ///< the desktop's Open dialog for a recording to start from
  kStartFromRecording,  ///< autocalibrate the recording Request::text and start from it
  kCancelRecording,     ///< stop reading the recording
  kForgetRecording,     ///< the desk poses alone again
  kWriteToDevice,  ///< put the calibration in the connected Axivity's metadata (index 1: confirmed)
};

/// A key as the GLFW backend reports it (GLFW key codes), with modifiers.
struct KeyPress {
  int key = 0;
  bool ctrl = false;
  bool shift = false;
};

/// One row of the shortcut table.
struct Shortcut {
  Action action;
  KeyPress press;
  const char* keys;         ///< how the help shows it: "Space", "Ctrl+S"
  const char* description;  ///< what it does
};

/// Every shortcut, in the order the help lists them.
std::span<const Shortcut> shortcuts();

/// The action of a key press, or nullopt. While a text field has the keyboard
/// (text_input_active), only Ctrl shortcuts apply, so typing a file name never captures.
std::optional<Action> actionForKey(const KeyPress& press, bool text_input_active);

/// Actions of the keys pressed this frame, in order.
std::vector<Action> actionsForKeys(std::span<const KeyPress> presses, bool text_input_active);

}  // namespace icocal::ui
