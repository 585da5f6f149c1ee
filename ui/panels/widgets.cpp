#include "ui/panels/widgets.hpp"

#include "ui/desktop/layout_check.hpp"
#include "ui/render/theme.hpp"

namespace icocal::ui {

namespace {
const char* g_panel_title = "";
}  // namespace

std::vector<PanelBox>& framePanels() {
  static std::vector<PanelBox> panels;
  return panels;
}

bool beginPanel(const char* title, const Rect& r, ImGuiWindowFlags extra) {
  g_panel_title = title;
  ImGui::SetNextWindowPos(ImVec2(r.x, r.y));
  ImGui::SetNextWindowSize(ImVec2(r.w, r.h));
  // No background of its own: the app clears the window in kPanelBackground and paints only
  // the gaps between panels in the window's colour before ImGui draws (a full-size blended
  // quad per panel on a software renderer costs milliseconds).
  ImGui::SetNextWindowBgAlpha(0.0f);
  return ImGui::Begin(title, nullptr,
                      ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                          ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoBringToFrontOnFocus |
                          extra);
}

void endPanel() {
  const ImVec2 pos = ImGui::GetWindowPos(), size = ImGui::GetWindowSize();
  framePanels().push_back({g_panel_title, Rect{pos.x, pos.y, size.x, size.y},
                           ImGui::GetScrollMaxX(), ImGui::GetScrollMaxY()});
  ImGui::End();
}

void heading(const char* text) {
  ImGui::Spacing();
  ImGui::PushFont(headingFont());
  ImGui::TextUnformatted(text);
  ImGui::PopFont();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  ImGui::GetWindowDrawList()->AddLine(ImVec2(p.x, p.y - 2),
                                      ImVec2(p.x + ImGui::GetContentRegionAvail().x, p.y - 2),
                                      ImGui::GetColorU32(ImGuiCol_Separator));
  ImGui::Spacing();
}

void labelValue(const char* label, const char* value, float value_x, ImVec4 colour) {
  ImGui::TextColored(kDim, "%s", label);
  ImGui::SameLine(value_x);
  if (colour.w > 0)
    ImGui::TextColored(colour, "%s", value);
  else
    ImGui::TextUnformatted(value);
}

void statusDot(const Rgb& c) {
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float h = ImGui::GetTextLineHeight();
  ImGui::GetWindowDrawList()->AddCircleFilled(ImVec2(p.x + h * 0.35f, p.y + h * 0.55f), h * 0.3f,
                                              packColour(c));
  ImGui::Dummy(ImVec2(h * 0.8f, h));
  ImGui::SameLine();
}

void helpMarker(const char* text) {
  ImGui::SameLine();
  ImGui::TextDisabled("(?)");
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.0f);
    ImGui::TextUnformatted(text);
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

void probeItem(std::vector<std::pair<std::string, Rect>>& probes, const char* name) {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  probes.emplace_back(name, Rect{a.x, a.y, b.x - a.x, b.y - a.y});
}

}  // namespace icocal::ui
