// Reads this frame's key presses from ImGui and turns them into actions (ui/control/shortcuts.hpp).
#pragma once

namespace icocal::ui {

struct AppState;

/// Appends the actions of the shortcut keys pressed this frame to state.actions.
void collectShortcuts(AppState& state);

}  // namespace icocal::ui
