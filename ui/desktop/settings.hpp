// Settings and window layout kept between runs in $XDG_CONFIG_HOME/icocal/settings.json
// (~/.config/icocal when XDG_CONFIG_HOME is unset).
#pragma once

#include <string>

#include "core/model/gravity.hpp"
#include "core/model/result.hpp"
#include "ui/scene/camera.hpp"

namespace icocal::ui {

/// Local gravity where sensors are calibrated (Results → Local gravity…), as the user gave it:
/// not at all (standard g assumed), a value in m/s², or a latitude with an altitude. Calibrated
/// output stays in units of local g; the value is recorded in each calibration file saved.
struct GravityChoice {
  enum class Mode { kNotSet, kValue, kLatitude };
  Mode mode = Mode::kNotSet;
  double g_m_s2 = kStandardGravity;  ///< kValue: m/s²
  double latitude_deg = 0.0;         ///< kLatitude: degrees, north positive
  double altitude_m = 0.0;           ///< kLatitude: metres above sea level
  bool operator==(const GravityChoice&) const = default;
};

/// The setting a choice gives, with the same core conversions as the CLI's --gravity and
/// --latitude/--altitude (gravityFromValue, gravityFromLatitude); an error (what is wrong and
/// the valid range) for a value no place on the Earth has.
Result<GravitySetting> gravitySettingFor(const GravityChoice& choice);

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
  GravityChoice gravity;
  /// Not saved: what loadSettings could not use and set back to its default ("" when nothing),
  /// for the app to say.
  std::string warning;
};

/// $XDG_CONFIG_HOME/icocal, or $HOME/.config/icocal.
std::string configDirectory();

/// $XDG_STATE_HOME/icocal, or $HOME/.local/state/icocal: where the session journal lives.
std::string stateDirectory();

/// Reads settings from a JSON file; a missing file gives defaults, a corrupt one an error
/// (the caller keeps defaults and says so). Unknown keys are ignored. A local gravity that is
/// not valid (an unknown mode, a value out of range) is not applied: gravity is then not set,
/// and Settings::warning says what was wrong.
Result<Settings> loadSettings(const std::string& path);

/// The settings as the JSON text saveSettings() writes (to tell whether they changed).
std::string settingsText(const Settings& settings);

/// Writes settings atomically (temporary file + rename), creating the directory.
Status saveSettings(const Settings& settings, const std::string& path);

}  // namespace icocal::ui
