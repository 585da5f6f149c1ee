// Keyboard shortcuts: which key does what, kept apart from ImGui so it is testable and the
// help overlay lists the same table the app uses.
#pragma once

#include <optional>
#include <span>
#include <vector>

namespace icocal::ui {

/// Things a shortcut (or a button) asks the app to do.
enum class Action {
  kCapture,            ///< Space: capture the pose being held
  kUndo,               ///< Backspace (or Ctrl+Z): remove the last capture
  kToggleAutoCapture,  ///< A
  kResetView,          ///< R
  kSaveCalibration,    ///< Ctrl+S
  kToggleHelp,         ///< F1 or ?
  kQuit,               ///< Ctrl+Q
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
