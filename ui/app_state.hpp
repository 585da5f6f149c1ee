// The one state of the app, passed by reference to every panel each frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ui/heat_map.hpp"
#include "ui/layout.hpp"
#include "ui/settings.hpp"
#include "ui/shortcuts.hpp"
#include "ui/sphere_model.hpp"

namespace icocal::ui {

/// Everything the panels read and the actions they ask for.
struct AppState {
  Settings settings;
  float scale = 1.0f;  ///< UI scale (monitor content scale or the setting)
  Layout layout;
  double time_s = 0.0;  ///< seconds since start

  SphereModel sphere;
  HeatMap heat;                       ///< cached heat map of sphere.design
  std::uint64_t design_revision = 0;  ///< bumped whenever sphere.design changes
  std::uint64_t heat_revision = ~std::uint64_t{0};

  std::vector<Action> actions;  ///< asked for this frame (shortcuts and buttons)
  bool show_help = false;
  bool show_guide = false;
  bool animating = false;  ///< a panel wants the next frame soon (drag, streaming)
  bool quit = false;       ///< leave the main loop (settings and session are kept)
  std::string notice;      ///< one-line message for the status bar

  /// Asks for an action (applied by the app after the panels are drawn).
  void request(Action a) { actions.push_back(a); }
  /// Heat map of the current design, recomputed only when the design changed.
  const HeatMap& heatMap() {
    if (heat_revision != design_revision) {
      heat = heatMapFor(sphere.design);
      heat_revision = design_revision;
    }
    return heat;
  }
};

}  // namespace icocal::ui
