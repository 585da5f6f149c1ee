#include "ui/desktop/settings.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <nlohmann/json.hpp>

namespace icocal::ui {

namespace {

const char* modeName(GravityChoice::Mode m) {
  switch (m) {
    case GravityChoice::Mode::kNotSet:
      return "not set";
    case GravityChoice::Mode::kValue:
      return "value";
    case GravityChoice::Mode::kLatitude:
      return "latitude";
  }
  return "not set";
}

}  // namespace

Result<GravitySetting> gravitySettingFor(const GravityChoice& c) {
  switch (c.mode) {
    case GravityChoice::Mode::kNotSet:
      return GravitySetting{};
    case GravityChoice::Mode::kValue:
      return gravityFromValue(c.g_m_s2);
    case GravityChoice::Mode::kLatitude:
      return gravityFromLatitude(c.latitude_deg, c.altitude_m);
  }
  return GravitySetting{};
}

std::string configDirectory() {
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg != nullptr && xdg[0] == '/')
    return std::string(xdg) + "/icocal";
  if (const char* home = std::getenv("HOME"); home != nullptr && home[0] != '\0')
    return std::string(home) + "/.config/icocal";
  return ".icocal";
}

std::string stateDirectory() {
  if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg != nullptr && xdg[0] == '/')
    return std::string(xdg) + "/icocal";
  if (const char* home = std::getenv("HOME"); home != nullptr && home[0] != '\0')
    return std::string(home) + "/.local/state/icocal";
  return ".icocal";
}

Result<Settings> loadSettings(const std::string& path) {
  Settings s;
  std::ifstream in(path);
  if (!in) return s;
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object())
    return Error{"settings file " + path +
                 " is not valid JSON; using defaults (it will be rewritten)"};
  auto get = [&](const char* key, auto& value) {
    auto it = j.find(key);
    if (it == j.end()) return;
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, bool>) {
      if (it->is_boolean()) value = it->template get<bool>();
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (it->is_string()) value = it->template get<std::string>();
    } else {
      if (it->is_number()) value = it->template get<T>();
    }
  };
  get("window_width", s.window_width);
  get("window_height", s.window_height);
  get("window_x", s.window_x);
  get("window_y", s.window_y);
  get("left_column", s.left_column);
  get("right_column", s.right_column);
  get("device_view_height", s.device_view_height);
  get("auto_capture", s.auto_capture);
  get("first_run_guide_done", s.first_run_guide_done);
  get("last_source", s.last_source);
  get("export_directory", s.export_directory);
  get("ui_scale", s.ui_scale);
  get("camera_yaw_deg", s.camera.yaw_deg);
  get("camera_pitch_deg", s.camera.pitch_deg);
  get("camera_distance", s.camera.distance);
  // Local gravity: applied only when valid, else not set, and the app says why.
  if (j.contains("gravity")) {
    const nlohmann::json& g = j["gravity"];
    std::string problem;
    GravityChoice c;
    const auto number = [&](const char* key, double& value) {
      if (!g.contains(key)) return;
      if (g[key].is_number())
        value = g[key].get<double>();
      else if (problem.empty())
        problem = std::string("its ") + key + " is not a number";
    };
    if (!g.is_object()) {
      problem = "it is not an object";
    } else {
      const std::string mode =
          g.contains("mode") && g["mode"].is_string() ? g["mode"].get<std::string>() : "";
      if (mode == "value")
        c.mode = GravityChoice::Mode::kValue;
      else if (mode == "latitude")
        c.mode = GravityChoice::Mode::kLatitude;
      else if (mode != "not set")
        problem = "its mode is not \"not set\", \"value\" or \"latitude\"";
      number("m_s2", c.g_m_s2);
      number("latitude_deg", c.latitude_deg);
      number("altitude_m", c.altitude_m);
      if (problem.empty())
        if (auto ok = gravitySettingFor(c); !ok) problem = ok.error().message;
    }
    if (problem.empty()) {
      s.gravity = c;
    } else {
      s.warning = "The local gravity in " + path + " was not used (" + problem +
                  "): gravity is not set, standard g is assumed. Set it again in Results → Local "
                  "gravity.";
    }
  }
  // Keep what was read within sane limits: a hand-edited file must not break the layout.
  if (s.window_width < 640 || s.window_width > 16384) s.window_width = Settings{}.window_width;
  if (s.window_height < 480 || s.window_height > 16384) s.window_height = Settings{}.window_height;
  if (!(s.left_column >= 240 && s.left_column <= 900)) s.left_column = Settings{}.left_column;
  if (!(s.right_column >= 240 && s.right_column <= 900)) s.right_column = Settings{}.right_column;
  if (!(s.device_view_height >= 0.15f && s.device_view_height <= 0.6f))
    s.device_view_height = Settings{}.device_view_height;
  if (!(s.ui_scale == 0.0f || (s.ui_scale >= 0.5f && s.ui_scale <= 4.0f))) s.ui_scale = 0.0f;
  s.camera.orbit(0.0f, 0.0f);
  s.camera.zoom(0.0f);
  return s;
}

std::string settingsText(const Settings& s) {
  const nlohmann::json j = {
      {"window_width", s.window_width},
      {"window_height", s.window_height},
      {"window_x", s.window_x},
      {"window_y", s.window_y},
      {"left_column", s.left_column},
      {"right_column", s.right_column},
      {"device_view_height", s.device_view_height},
      {"auto_capture", s.auto_capture},
      {"first_run_guide_done", s.first_run_guide_done},
      {"last_source", s.last_source},
      {"export_directory", s.export_directory},
      {"ui_scale", s.ui_scale},
      {"camera_yaw_deg", s.camera.yaw_deg},
      {"camera_pitch_deg", s.camera.pitch_deg},
      {"camera_distance", s.camera.distance},
      {"gravity",
       {{"mode", modeName(s.gravity.mode)},
        {"m_s2", s.gravity.g_m_s2},
        {"latitude_deg", s.gravity.latitude_deg},
        {"altitude_m", s.gravity.altitude_m}}},
  };
  return j.dump(2) + "\n";
}

Status saveSettings(const Settings& s, const std::string& path) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  if (ec) return Error{"cannot create " + p.parent_path().string() + ": " + ec.message()};
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    if (!out)
      return Error{"cannot write " + temporary + ": check the permissions of the directory"};
    out << settingsText(s);
    if (!out.flush()) return Error{"cannot write " + temporary + ": disk full?"};
  }
  std::filesystem::rename(temporary, p, ec);
  if (ec) return Error{"cannot replace " + path + ": " + ec.message()};
  return Ok{};
}

}  // namespace icocal::ui
