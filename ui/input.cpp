#include "ui/input.hpp"

#include <vector>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "ui/app_state.hpp"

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
}

}  // namespace icocal::ui
