// The dashboard layout: three columns (Device + Capture | sphere + device view | Results +
// Export) sized from the window and the saved column widths.
#pragma once

#include "ui/settings.hpp"

namespace icocal::ui {

/// A rectangle in window pixels (top-left origin).
struct Rect {
  float x = 0.0f, y = 0.0f, w = 0.0f, h = 0.0f;
};

/// Where each panel goes this frame.
struct Layout {
  Rect menu_bar;
  Rect device_panel, capture_panel;
  Rect sphere_view, device_view;
  Rect results_panel, export_panel;
};

/// Layout for a window of width × height pixels, a menu bar of menu_height and UI scale.
Layout computeLayout(float width, float height, float menu_height, float scale,
                     const Settings& settings);

}  // namespace icocal::ui
