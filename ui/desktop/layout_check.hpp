// Checks a drawn frame for text that is cut or overlaps: every panel's content fits inside it
// (no hidden overflow to scroll to), no glyph sticks out of the panel it belongs to, and no
// two glyphs of different text overlap. The app collects the frame with collectLayout() after
// ImGui::Render() (--layout-report); the check itself is pure and tested on its own.
#pragma once

#include <string>
#include <vector>

#include "ui/desktop/layout.hpp"

namespace icocal::ui {

/// A panel window of the frame.
struct PanelBox {
  std::string name;
  Rect rect;
  float hidden_x = 0.0f;  ///< content beyond the right edge (px), ImGui's scroll range
  float hidden_y = 0.0f;  ///< content below the bottom edge (px)
};

/// One glyph quad of the frame, with the window (draw list) it was drawn in.
struct GlyphBox {
  Rect rect;
  int panel = -1;    ///< index into the panels, −1 when drawn outside them (menus, popups)
  int sequence = 0;  ///< its order in that draw list: neighbours of one text touch
  bool cut = false;  ///< partly hidden by the clip rectangle (text cut at an edge)
  /// The character the quad draws, found from its atlas UVs; 0 when no glyph of the atlas
  /// has them (an icon, a glyph the clip rectangle trimmed on the CPU).
  unsigned codepoint = 0;
};

struct FrameLayout {
  float width = 0.0f, height = 0.0f;
  std::vector<PanelBox> panels;
  std::vector<GlyphBox> glyphs;
};

/// What is wrong with the frame, one line each; empty when everything fits.
std::vector<std::string> checkLayout(const FrameLayout& frame);

/// The text a panel shows, one line per row of glyphs in drawing order (a glyph left of or
/// below the previous one starts a line; a gap wider than a third of the glyph height is a
/// space), as UTF-8; '?' for a quad that is no glyph of the atlas. What a reader of the screen
/// sees, for tests: a line drawn outside the visible panel is not in it.
std::vector<std::string> panelText(const FrameLayout& frame, int panel);

/// The frame ImGui has just rendered (call after ImGui::Render()), for the named panels.
FrameLayout collectLayout(const std::vector<PanelBox>& panels);

}  // namespace icocal::ui
