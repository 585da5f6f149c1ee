#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "ui/capture_controller.hpp"
#include "ui/settings.hpp"

namespace icocal::ui {
namespace {

std::filesystem::path tempDir(const char* name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("icocal_ui_" + std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Settings, RoundTripThroughTheFile) {
  const auto dir = tempDir("settings");
  Settings s;
  s.window_width = 1600;
  s.window_height = 900;
  s.auto_capture = false;
  s.first_run_guide_done = true;
  s.last_source = "serial:/dev/ttyACM0";
  s.camera.orbit(40, -20);
  const std::string path = (dir / "sub" / "settings.json").string();
  ASSERT_TRUE(saveSettings(s, path).ok());
  const auto back = loadSettings(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->window_width, 1600);
  EXPECT_EQ(back->window_height, 900);
  EXPECT_FALSE(back->auto_capture);
  EXPECT_TRUE(back->first_run_guide_done);
  EXPECT_EQ(back->last_source, "serial:/dev/ttyACM0");
  EXPECT_FLOAT_EQ(back->camera.yaw_deg, s.camera.yaw_deg);
  EXPECT_FLOAT_EQ(back->camera.pitch_deg, s.camera.pitch_deg);
  std::filesystem::remove_all(dir);
}

TEST(Settings, MissingFileGivesDefaultsCorruptFileAnError) {
  const auto dir = tempDir("corrupt");
  const auto missing = loadSettings((dir / "none.json").string());
  ASSERT_TRUE(missing.ok());
  EXPECT_EQ(missing->window_width, Settings{}.window_width);
  const std::string path = (dir / "settings.json").string();
  std::ofstream(path) << "{\"window_width\": 1600,";
  const auto corrupt = loadSettings(path);
  ASSERT_FALSE(corrupt.ok());
  EXPECT_NE(corrupt.error().message.find("not valid JSON"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Settings, OutOfRangeValuesFallBackToDefaults) {
  const auto dir = tempDir("range");
  const std::string path = (dir / "settings.json").string();
  std::ofstream(path) << R"({"window_width": 5, "left_column": 1e9, "ui_scale": -3,
                            "camera_pitch_deg": 500, "camera_distance": 0.01, "auto_capture": "yes"})";
  const auto s = loadSettings(path);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->window_width, Settings{}.window_width);
  EXPECT_FLOAT_EQ(s->left_column, Settings{}.left_column);
  EXPECT_FLOAT_EQ(s->ui_scale, 0.0f);
  EXPECT_FLOAT_EQ(s->camera.pitch_deg, 89.0f);
  EXPECT_FLOAT_EQ(s->camera.distance, OrbitCamera::kMinDistance);
  EXPECT_TRUE(s->auto_capture);  // a string is not a bool: default kept
  std::filesystem::remove_all(dir);
}

TEST(Settings, XdgDirectories) {
  const char* old_config = std::getenv("XDG_CONFIG_HOME");
  const std::string saved = old_config ? old_config : "";
  setenv("XDG_CONFIG_HOME", "/tmp/xdg-config", 1);
  setenv("XDG_STATE_HOME", "/tmp/xdg-state", 1);
  EXPECT_EQ(configDirectory(), "/tmp/xdg-config/icocal");
  EXPECT_EQ(stateDirectory(), "/tmp/xdg-state/icocal");
  setenv("XDG_CONFIG_HOME", "relative/ignored", 1);
  setenv("HOME", "/home/clinician", 1);
  EXPECT_EQ(configDirectory(), "/home/clinician/.config/icocal");
  if (old_config)
    setenv("XDG_CONFIG_HOME", saved.c_str(), 1);
  else
    unsetenv("XDG_CONFIG_HOME");
  unsetenv("XDG_STATE_HOME");
}

TEST(ExportName, DeviceSerialAndDate) {
  SensorIdentity d;
  d.name = "μ-IMU HID (rev 2)";
  d.serial = "SN 0001/a";
  EXPECT_EQ(defaultExportStem(d, "2026-12-13"), "IMU-HID-rev-2_SN-0001-a_2026-12-13");
  d.name = "";
  d.serial = "";
  EXPECT_EQ(defaultExportStem(d, "2026-12-13"), "sim_2026-12-13");
}

}  // namespace
}  // namespace icocal::ui
