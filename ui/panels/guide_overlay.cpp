// The first-run guide (three steps) and the keyboard-shortcut help, as modal windows.
#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"

namespace icocal::ui {

namespace {

class GuideOverlay final : public Panel {
 public:
  const char* title() const override { return "Guide"; }

  void draw(AppState& state) override {
    const ImGuiIO& io = ImGui::GetIO();
    const ImVec2 centre(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f);
    if (state.show_guide) {
      if (!ImGui::IsPopupOpen("Welcome to icocal")) ImGui::OpenPopup("Welcome to icocal");
      ImGui::SetNextWindowPos(centre, ImGuiCond_Always, ImVec2(0.5f, 0.5f));
      ImGui::SetNextWindowSize(ImVec2(520 * state.scale, 0));
      if (ImGui::BeginPopupModal("Welcome to icocal", nullptr,
                                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize)) {
        ImGui::PushTextWrapPos(0);
        ImGui::TextColored(kDim, "Calibrating the accelerometer takes about two minutes.");
        step(1, "Plug in the sensor",
             "Choose it in the Device panel (the simulator is there to try the app). "
             "Lay it on the desk: the 3D view shows how it is held.");
        step(2, "Follow the 12 poses",
             "Turn the sensor so it matches the blue ghost, then hold it still against the desk "
             "or a box. It is captured when the gauge fills. The next target turns blue on the "
             "sphere.");
        step(3, "Read the verdict, then export",
             "Results says \"Good enough\" with its reasons, or which pose to retake. Save the "
             "calibration file (or a C header for firmware) from Export.");
        ImGui::PopTextWrapPos();
        ImGui::Spacing();
        if (ImGui::Button("Start", ImVec2(120 * state.scale, 0))) {
          state.request(Action::kFinishGuide);
          ImGui::CloseCurrentPopup();
        }
        ImGui::SameLine();
        ImGui::TextColored(kDim, "F1 lists the keyboard shortcuts");
        ImGui::EndPopup();
      }
    }
    if (state.show_help) {
      ImGui::SetNextWindowPos(centre, ImGuiCond_Always, ImVec2(0.5f, 0.5f));
      bool open = true;
      if (ImGui::Begin("Keyboard shortcuts", &open,
                       ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse)) {
        if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_RowBg)) {
          for (const Shortcut& s : shortcuts()) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::PushFont(headingFont());
            ImGui::TextUnformatted(s.keys);
            ImGui::PopFont();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(s.description);
          }
          ImGui::EndTable();
        }
        ImGui::TextColored(
            kDim, "Mouse: drag the sphere to orbit, wheel to zoom, double-click to reset.");
      }
      ImGui::End();
      if (!open) state.show_help = false;
    }
  }

 private:
  static void step(int n, const char* title, const char* text) {
    ImGui::Spacing();
    ImGui::PushFont(headingFont());
    ImGui::TextColored(ImVec4(0.45f, 0.82f, 1.0f, 1.0f), "%d", n);
    ImGui::SameLine();
    ImGui::TextUnformatted(title);
    ImGui::PopFont();
    ImGui::Indent(18);
    ImGui::TextUnformatted(text);
    ImGui::Unindent(18);
  }
};

}  // namespace

std::unique_ptr<Panel> makeGuideOverlay() {
  return std::make_unique<GuideOverlay>();
}

}  // namespace icocal::ui
