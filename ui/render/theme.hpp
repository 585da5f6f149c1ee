// The app's look: a calm dark theme, DejaVu Sans at the UI scale (with the Greek letters and
// symbols the metrics use), and the window background colour.
#pragma once

struct ImFont;

namespace icocal::ui {

/// Background behind the panels.
inline constexpr float kWindowBackground[3] = {0.055f, 0.060f, 0.072f};

/// Background of the dashboard panels (cleared by the app, see beginPanel()).
inline constexpr float kPanelBackground[3] = {24 / 255.0f, 26 / 255.0f, 32 / 255.0f};

/// Sets ImGui's style (colours, rounding, spacing) scaled by `scale`.
void applyTheme(float scale);

/// Loads the UI fonts at 15 px × scale (regular, and a bold one for headings); falls back to
/// ImGui's built-in font when DejaVu is not installed.
void loadFonts(float scale);

/// The bold heading font (the regular one when bold is unavailable).
ImFont* headingFont();
/// The large font for big numbers (progress, verdict).
ImFont* largeFont();

}  // namespace icocal::ui
