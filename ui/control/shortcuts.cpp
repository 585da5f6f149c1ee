#include "ui/control/shortcuts.hpp"

#include <array>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace icocal::ui {

std::span<const Shortcut> shortcuts() {
  static const std::array<Shortcut, 10> kTable = {{
      {Action::kCapture, {GLFW_KEY_SPACE}, "Space", "Capture the pose you hold at a target"},
      {Action::kCaptureFree, {GLFW_KEY_F}, "F", "Capture it as a free pose, off the targets"},
      {Action::kUndo, {GLFW_KEY_BACKSPACE}, "Backspace", "Undo the last capture"},
      {Action::kUndo, {GLFW_KEY_Z, true}, "Ctrl+Z", "Undo the last capture"},
      {Action::kToggleAutoCapture, {GLFW_KEY_A}, "A", "Auto-capture on/off"},
      {Action::kResetView, {GLFW_KEY_R}, "R", "Reset the sphere view"},
      {Action::kSaveCalibration, {GLFW_KEY_S, true}, "Ctrl+S", "Save the calibration"},
      {Action::kToggleHelp, {GLFW_KEY_F1}, "F1", "Show or hide this help"},
      {Action::kToggleHelp, {GLFW_KEY_SLASH, false, true}, "?", "Show or hide this help"},
      {Action::kQuit, {GLFW_KEY_Q, true}, "Ctrl+Q", "Quit (the session is kept)"},
  }};
  return kTable;
}

std::optional<Action> actionForKey(const KeyPress& press, bool text_input_active) {
  if (text_input_active && !press.ctrl) return std::nullopt;
  for (const Shortcut& s : shortcuts()) {
    if (s.press.key != press.key || s.press.ctrl != press.ctrl) continue;
    if (s.press.shift && !press.shift) continue;
    if (!s.press.shift && press.shift && !s.press.ctrl) continue;
    return s.action;
  }
  return std::nullopt;
}

std::vector<Action> actionsForKeys(std::span<const KeyPress> presses, bool text_input_active) {
  std::vector<Action> actions;
  for (const KeyPress& p : presses)
    if (auto a = actionForKey(p, text_input_active)) actions.push_back(*a);
  return actions;
}

}  // namespace icocal::ui
