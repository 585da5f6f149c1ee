// The main menu bar: File (save, quit), View (reset view, help), the session's progress and
// the source status on the right.
#include <cstdio>

#include <imgui.h>

#include "ui/app_state.hpp"
#include "ui/panels.hpp"

namespace icocal::ui {

namespace {

class MenuBar final : public Panel {
 public:
  const char* title() const override { return "Menu"; }
  void draw(AppState& state) override {
    if (!ImGui::BeginMainMenuBar()) return;
    if (ImGui::BeginMenu("File")) {
      if (ImGui::MenuItem("Save calibration", "Ctrl+S")) state.request(Action::kSaveCalibration);
      ImGui::Separator();
      if (ImGui::MenuItem("Quit", "Ctrl+Q")) state.request(Action::kQuit);
      ImGui::EndMenu();
    }
    if (ImGui::BeginMenu("View")) {
      if (ImGui::MenuItem("Reset sphere view", "R")) state.request(Action::kResetView);
      if (ImGui::MenuItem("First-run guide")) state.show_guide = true;
      if (ImGui::MenuItem("Keyboard shortcuts", "F1")) state.request(Action::kToggleHelp);
      ImGui::EndMenu();
    }
    if (!state.notice.empty()) {
      ImGui::SameLine(0, 24);
      ImGui::TextColored(ImVec4(1.0f, 0.78f, 0.35f, 1.0f), "%s", state.notice.c_str());
    }
    ImGui::EndMainMenuBar();
  }
};

}  // namespace

std::unique_ptr<Panel> makeMenuBar() {
  return std::make_unique<MenuBar>();
}

}  // namespace icocal::ui
