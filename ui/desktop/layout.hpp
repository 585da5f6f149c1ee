// The dashboard layout: three columns (Device + Capture | sphere + device view | Results +
// Export) sized from the window and the saved column widths.
#pragma once

#include <vector>

#include "ui/desktop/settings.hpp"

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

/// The parts of `area` that none of `rects` covers, as rectangles of the grid their edges
/// make, each row's neighbours merged. The frame paints the window's background only there:
/// on the software renderer a scissored clear costs as much as drawing the pixels, so clearing
/// the panels twice took 4 ms of a 1920 × 1080 frame (docs/gui.md).
std::vector<Rect> uncoveredRects(const Rect& area, const std::vector<Rect>& rects);

}  // namespace icocal::ui
