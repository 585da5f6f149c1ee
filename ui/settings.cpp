#include "ui/settings.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <nlohmann/json.hpp>

namespace icocal::ui {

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
