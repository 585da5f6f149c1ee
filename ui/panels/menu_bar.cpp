// The main menu bar: File (sessions, save, quit), Settings (local gravity), View (reset view,
// guide, help), the session's notice on the right; and the app's questions: the "are you sure"
// window before a session is set aside, and the typed path where the desktop has no file dialog.
#include <algorithm>
#include <cstdio>

#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"

namespace icocal::ui {

namespace {

class MenuBar final : public Panel {
 public:
  const char* title() const override { return "Menu"; }
  void draw(AppState& state) override {
    if (ImGui::BeginMainMenuBar()) {
      fileMenu(state);
      if (ImGui::BeginMenu("Settings")) {
        if (ImGui::MenuItem("Local gravity\xe2\x80\xa6")) state.show_gravity = true;
        if (ImGui::IsItemHovered())
          ImGui::SetTooltip(
              "Where the sensors are calibrated (latitude, or a value in m/s\xc2\xb2): "
              "calibrated output stays in units of local g; the value is recorded in the file.");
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
        const float room = ImGui::GetContentRegionAvail().x;
        ImGui::PushClipRect(ImGui::GetCursorScreenPos(),
                            ImVec2(ImGui::GetCursorScreenPos().x + room,
                                   ImGui::GetCursorScreenPos().y + ImGui::GetFrameHeight()),
                            true);
        ImGui::TextColored(ImVec4(1.0f, 0.78f, 0.35f, 1.0f), "%s", state.notice.c_str());
        ImGui::PopClipRect();
        if (ImGui::IsItemHovered()) {
          ImGui::BeginTooltip();
          ImGui::PushTextWrapPos(ImGui::GetFontSize() * 35.0f);
          ImGui::TextUnformatted(state.notice.c_str());
          ImGui::PopTextWrapPos();
          ImGui::EndTooltip();
        }
      }
      ImGui::EndMainMenuBar();
    }
    confirmation(state);
    pathPrompt(state);
  }

 private:
  void fileMenu(AppState& state) {
    if (!ImGui::BeginMenu("File")) {
      listed_ = false;
      return;
    }
    if (!listed_) {  // the recent sessions, read once each time the menu opens
      state.request(Action::kListSessions);
      listed_ = true;
    }
    if (ImGui::MenuItem("New session")) state.request(Action::kNewSession);
    if (ImGui::MenuItem("Open session\xe2\x80\xa6")) state.request(Action::kBrowseSession);
    if (ImGui::BeginMenu("Recent sessions", !state.recent_sessions.empty())) {
      for (const RecentSession& r : state.recent_sessions) {
        if (ImGui::MenuItem(r.label.c_str())) state.request(Action::kOpenSession, r.path);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", r.path.c_str());
      }
      ImGui::EndMenu();
    }
    if (ImGui::MenuItem("Start from a recording\xe2\x80\xa6", nullptr, false,
                        !state.recording.running))
      state.request(Action::kBrowseRecording);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "Calibrate from what the sensor already recorded (.cwa, .gt3x, .bin, CSV, or an "
          "autocal result): its still moments count, and only the desk poses they miss are "
          "asked for.");
    ImGui::Separator();
    if (ImGui::MenuItem("Save calibration", "Ctrl+S")) state.request(Action::kSaveCalibration);
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) state.request(Action::kQuit);
    ImGui::EndMenu();
  }

  static void centreNext(AppState& state) {
    const ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f),
                            ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSize(ImVec2(std::min(520 * state.scale, io.DisplaySize.x - 40), 0));
  }

  void confirmation(AppState& state) {
    if (!state.confirm) return;
    const char* id = "Please confirm##confirm";
    if (!ImGui::IsPopupOpen(id)) ImGui::OpenPopup(id);
    centreNext(state);
    if (ImGui::BeginPopupModal(id, nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize)) {
      ImGui::PushFont(headingFont());
      ImGui::TextUnformatted(state.confirm->title.c_str());
      ImGui::PopFont();
      ImGui::PushTextWrapPos(0);
      ImGui::TextUnformatted(state.confirm->question.c_str());
      ImGui::PopTextWrapPos();
      ImGui::Spacing();
      if (ImGui::Button(state.confirm->yes.c_str())) {
        const Request r = state.confirm->on_yes;
        state.requests.push_back(r);
        state.confirm.reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) {
        state.confirm.reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
  }

  void pathPrompt(AppState& state) {
    if (!state.path_prompt) {
      prompt_open_ = false;
      return;
    }
    const char* id = "Type a path##path_prompt";
    if (!prompt_open_) {
      std::snprintf(path_, sizeof path_, "%s", state.path_prompt->path.c_str());
      ImGui::OpenPopup(id);
      prompt_open_ = true;
      focus_ = true;
    }
    centreNext(state);
    if (ImGui::BeginPopupModal(id, nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize)) {
      ImGui::PushFont(headingFont());
      ImGui::TextUnformatted(state.path_prompt->title.c_str());
      ImGui::PopFont();
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kDim,
                         "No desktop file dialog (zenity or kdialog) was found: type the full "
                         "path and press Enter.");
      ImGui::PopTextWrapPos();
      ImGui::SetNextItemWidth(-1);
      if (focus_) {
        ImGui::SetKeyboardFocusHere();
        focus_ = false;
      }
      const bool enter = ImGui::InputText("##typed_path", path_, sizeof path_,
                                          ImGuiInputTextFlags_EnterReturnsTrue);
      probeItem(state.probes, "typed_path");
      if (ImGui::Button("OK") || enter) {
        state.request(state.path_prompt->action, path_, state.path_prompt->index);
        if (state.path_prompt->action == Action::kExport) {
          state.chosen_path = path_;
          ++state.chosen_path_revision;
        }
        state.path_prompt.reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) {
        state.path_prompt.reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
  }

  bool listed_ = false;
  bool prompt_open_ = false;
  bool focus_ = false;
  char path_[1024] = "";
};

}  // namespace

std::unique_ptr<Panel> makeMenuBar() {
  return std::make_unique<MenuBar>();
}

}  // namespace icocal::ui
