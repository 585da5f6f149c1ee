// Settings and window layout kept between runs in $XDG_CONFIG_HOME/icocal/settings.json
// (~/.config/icocal when XDG_CONFIG_HOME is unset).
#pragma once

#include <string>

#include "core/model/result.hpp"
#include "ui/camera.hpp"

namespace icocal::ui {

/// What the app remembers between runs.
struct Settings {
  int window_width = 1280;
  int window_height = 800;
  int window_x = -1;  ///< −1: let the window manager place it
  int window_y = -1;
  float left_column = 340.0f;        ///< width of the Device/Capture column (px at scale 1)
  float right_column = 370.0f;       ///< width of the Results/Export column
  float device_view_height = 0.34f;  ///< fraction of the centre column under the sphere
  bool auto_capture = true;
  bool first_run_guide_done = false;
  std::string last_source = "sim";
  std::string export_directory;  ///< empty: the current directory
  float ui_scale = 0.0f;         ///< 0: from the monitor's content scale
  OrbitCamera camera;
};

/// $XDG_CONFIG_HOME/icocal, or $HOME/.config/icocal.
std::string configDirectory();

/// $XDG_STATE_HOME/icocal, or $HOME/.local/state/icocal: where the session journal lives.
std::string stateDirectory();

/// Reads settings from a JSON file; a missing file gives defaults, a corrupt one an error
/// (the caller keeps defaults and says so). Unknown keys are ignored.
Result<Settings> loadSettings(const std::string& path);

/// The settings as the JSON text saveSettings() writes (to tell whether they changed).
std::string settingsText(const Settings& settings);

/// Writes settings atomically (temporary file + rename), creating the directory.
Status saveSettings(const Settings& settings, const std::string& path);

}  // namespace icocal::ui
