// Small ImGui helpers the panels share: fixed dashboard windows, headings, label/value rows.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <imgui.h>

#include "ui/desktop/layout.hpp"
#include "ui/scene/colour_scale.hpp"

namespace icocal::ui {

/// Begins a panel window fixed at rect (the dashboard layout). Always pair with endPanel().
bool beginPanel(const char* title, const Rect& rect, ImGuiWindowFlags extra = 0);
void endPanel();

/// The panels drawn this frame with how much of their content is hidden (for the layout
/// check); the app clears it at the start of each frame.
struct PanelBox;
std::vector<PanelBox>& framePanels();

/// A section heading in the bold font with a thin rule under it.
void heading(const char* text);

/// A "label ........ value" row: label in the dim colour, value aligned at `value_x`.
void labelValue(const char* label, const char* value, float value_x,
                ImVec4 colour = ImVec4(0, 0, 0, 0));

/// A small coloured dot on the text line (status lights).
void statusDot(const Rgb& colour);

/// Records the last item's rectangle under `name` (for --trace and the GUI tests).
void probeItem(std::vector<std::pair<std::string, Rect>>& probes, const char* name);

/// A "(?)" that shows text as a tooltip.
void helpMarker(const char* text);

/// Colours used for good / warning / bad figures.
inline const ImVec4 kGood{0.36f, 0.86f, 0.52f, 1.0f};
inline const ImVec4 kWarn{1.00f, 0.74f, 0.32f, 1.0f};
inline const ImVec4 kBad{1.00f, 0.40f, 0.45f, 1.0f};
inline const ImVec4 kDim{0.60f, 0.63f, 0.70f, 1.0f};

}  // namespace icocal::ui
