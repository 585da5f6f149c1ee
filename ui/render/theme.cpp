#include "ui/render/theme.hpp"

#include <filesystem>

#include <imgui.h>

namespace icocal::ui {

namespace {
ImFont* g_heading = nullptr;
ImFont* g_large = nullptr;

ImVec4 rgb(int r, int g, int b, float a = 1.0f) {
  return ImVec4(static_cast<float>(r) / 255.0f, static_cast<float>(g) / 255.0f,
                static_cast<float>(b) / 255.0f, a);
}
}  // namespace

ImFont* headingFont() {
  return g_heading ? g_heading : ImGui::GetFont();
}
ImFont* largeFont() {
  return g_large ? g_large : ImGui::GetFont();
}

void applyTheme(float scale) {
  ImGuiStyle& s = ImGui::GetStyle();
  ImGui::StyleColorsDark(&s);
  s.WindowRounding = 0.0f;  // square: panel backgrounds are the window's clear (ui/app.cpp)
  s.ChildRounding = 4.0f;
  s.FrameRounding = 4.0f;
  s.GrabRounding = 4.0f;
  s.PopupRounding = 4.0f;
  s.ScrollbarRounding = 6.0f;
  s.TabRounding = 4.0f;
  s.WindowBorderSize = 0.0f;
  s.FrameBorderSize = 0.0f;
  s.WindowPadding = ImVec2(12, 10);
  s.FramePadding = ImVec2(8, 4);
  s.ItemSpacing = ImVec2(8, 6);
  s.ItemInnerSpacing = ImVec2(6, 4);
  s.WindowTitleAlign = ImVec2(0.0f, 0.5f);
  s.ScrollbarSize = 12.0f;

  ImVec4* c = s.Colors;
  c[ImGuiCol_Text] = rgb(226, 229, 236);
  c[ImGuiCol_TextDisabled] = rgb(132, 138, 152);
  c[ImGuiCol_WindowBg] = rgb(24, 26, 32);
  c[ImGuiCol_ChildBg] = rgb(30, 33, 40);
  c[ImGuiCol_PopupBg] = rgb(30, 33, 41, 0.98f);
  c[ImGuiCol_Border] = rgb(52, 56, 68);
  c[ImGuiCol_FrameBg] = rgb(38, 42, 52);
  c[ImGuiCol_FrameBgHovered] = rgb(48, 54, 68);
  c[ImGuiCol_FrameBgActive] = rgb(56, 64, 82);
  c[ImGuiCol_TitleBg] = rgb(32, 35, 43);
  c[ImGuiCol_TitleBgActive] = rgb(32, 35, 43);
  c[ImGuiCol_TitleBgCollapsed] = rgb(32, 35, 43);
  c[ImGuiCol_MenuBarBg] = rgb(20, 22, 27);
  c[ImGuiCol_CheckMark] = rgb(82, 196, 255);
  c[ImGuiCol_SliderGrab] = rgb(82, 170, 240);
  c[ImGuiCol_SliderGrabActive] = rgb(110, 190, 255);
  c[ImGuiCol_Button] = rgb(46, 92, 140);
  c[ImGuiCol_ButtonHovered] = rgb(58, 112, 168);
  c[ImGuiCol_ButtonActive] = rgb(70, 128, 190);
  c[ImGuiCol_Header] = rgb(44, 60, 84);
  c[ImGuiCol_HeaderHovered] = rgb(54, 76, 106);
  c[ImGuiCol_HeaderActive] = rgb(62, 88, 124);
  c[ImGuiCol_Separator] = rgb(52, 56, 68);
  c[ImGuiCol_PlotHistogram] = rgb(82, 170, 240);
  c[ImGuiCol_PlotHistogramHovered] = rgb(120, 200, 255);
  c[ImGuiCol_TableHeaderBg] = rgb(36, 40, 50);
  c[ImGuiCol_TableBorderStrong] = rgb(52, 56, 68);
  c[ImGuiCol_TableBorderLight] = rgb(42, 46, 56);
  c[ImGuiCol_TableRowBgAlt] = rgb(255, 255, 255, 0.025f);
  s.ScaleAllSizes(scale);
}

void loadFonts(float scale) {
  ImGuiIO& io = ImGui::GetIO();
  static const ImWchar kRanges[] = {
      0x0020, 0x00FF,  // Basic Latin, Latin-1 (°, ±, ², µ, ·)
      0x0370, 0x03FF,  // Greek (ξ, θ, σ, Δ)
      0x2010, 0x2027,  // dashes, bullet, ellipsis
      0x2070, 0x209F,  // super- and subscripts (⁻¹)
      0x2190, 0x21FF,  // arrows
      0x2200, 0x22FF,  // mathematical operators (−, ≤, ≥, ≈, √)
      0x25A0, 0x25FF,  // geometric shapes (●, ▶)
      0x2713, 0x2718,  // check marks
      0,
  };
  const char* regular = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  const char* bold = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";
  std::error_code ec;
  if (!std::filesystem::exists(regular, ec)) {
    ImFontConfig config;
    config.SizePixels = 13.0f * scale;
    io.Fonts->AddFontDefault(&config);
    return;
  }
  io.Fonts->AddFontFromFileTTF(regular, 15.0f * scale, nullptr, kRanges);
  if (std::filesystem::exists(bold, ec)) {
    g_heading = io.Fonts->AddFontFromFileTTF(bold, 15.0f * scale, nullptr, kRanges);
    g_large = io.Fonts->AddFontFromFileTTF(bold, 26.0f * scale, nullptr, kRanges);
  }
}

}  // namespace icocal::ui
