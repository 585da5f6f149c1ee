#include "ui/panels/input.hpp"

#include <vector>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/scene/held_sensor.hpp"

namespace icocal::ui {

void collectShortcuts(AppState& state) {
  const ImGuiIO& io = ImGui::GetIO();
  std::vector<KeyPress> presses;
  // The GLFW backend of ImGui 1.86 indexes io.KeysDown by GLFW key codes.
  for (const Shortcut& s : shortcuts()) {
    const int key = s.press.key;
    if (!ImGui::IsKeyPressed(key, /*repeat=*/false)) continue;
    const KeyPress p{key, io.KeyCtrl, io.KeyShift};
    bool seen = false;
    for (const KeyPress& q : presses) seen = seen || q.key == p.key;
    if (!seen) presses.push_back(p);
  }
  for (Action a : actionsForKeys(presses, io.WantTextInput)) state.request(a);

  // Turns of the simulated sensor held by hand: kKeyStepDeg a press (kFineKeyStepDeg with
  // Shift), repeating.
  state.hand.turns.clear();
  if (!state.hand.held && !state.hand.touring) return;
  if (io.WantTextInput || io.KeyCtrl) return;
  static const std::pair<int, TurnKey> kTurnKeys[] = {
      {GLFW_KEY_LEFT, TurnKey::kLeft},      {GLFW_KEY_RIGHT, TurnKey::kRight},
      {GLFW_KEY_UP, TurnKey::kUp},          {GLFW_KEY_DOWN, TurnKey::kDown},
      {GLFW_KEY_PAGE_UP, TurnKey::kPageUp}, {GLFW_KEY_PAGE_DOWN, TurnKey::kPageDown}};
  for (const auto& [key, turn] : kTurnKeys)
    if (ImGui::IsKeyPressed(key, /*repeat=*/true))
      state.hand.turns.emplace_back(turn, io.KeyShift ? kFineKeyStepDeg : kKeyStepDeg);
}

}  // namespace icocal::ui
