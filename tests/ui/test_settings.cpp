#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "ui/control/capture_controller.hpp"
#include "ui/desktop/settings.hpp"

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

// Local gravity (Results → Local gravity): kept between runs, and a value that is not valid is
// not applied but said.
TEST(Settings, LocalGravityRoundTripsAndBecomesTheSettingTheCliWouldMake) {
  const auto dir = tempDir("gravity");
  const std::string path = (dir / "settings.json").string();
  Settings s;
  EXPECT_EQ(s.gravity.mode, GravityChoice::Mode::kNotSet);
  EXPECT_FALSE(gravitySettingFor(s.gravity)->set);
  s.gravity.mode = GravityChoice::Mode::kLatitude;
  s.gravity.latitude_deg = 60.0;
  s.gravity.altitude_m = 1000.0;
  ASSERT_TRUE(saveSettings(s, path).ok());
  auto back = loadSettings(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->gravity, s.gravity);
  EXPECT_EQ(back->warning, "");
  const auto g = gravitySettingFor(back->gravity);
  ASSERT_TRUE(g.ok());
  // What `icocal calibrate --latitude 60 --altitude 1000` records.
  EXPECT_EQ(g->g_m_s2, gravityFromLatitude(60.0, 1000.0)->g_m_s2);
  EXPECT_EQ(g->source, "WGS-84 normal gravity at latitude 60.0000°, altitude 1000 m");
  EXPECT_TRUE(g->set);
  s.gravity = {GravityChoice::Mode::kValue, 9.8127, 60.0, 1000.0};
  ASSERT_TRUE(saveSettings(s, path).ok());
  back = loadSettings(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->gravity, s.gravity);  // the latitude is kept beside the value
  EXPECT_EQ(gravitySettingFor(back->gravity)->g_m_s2, 9.8127);
  EXPECT_EQ(gravitySettingFor(back->gravity)->source, "given by the user");
  std::filesystem::remove_all(dir);
}

TEST(Settings, ALocalGravityThatIsNotValidIsNotAppliedButSaid) {
  const auto dir = tempDir("gravity_bad");
  const std::string path = (dir / "settings.json").string();
  const auto load = [&](const std::string& gravity) {
    std::ofstream(path) << R"({"window_width": 1600, "gravity": )" << gravity << "}";
    auto s = loadSettings(path);
    EXPECT_TRUE(s.ok());
    EXPECT_EQ(s->window_width, 1600);  // the rest of the file is used
    EXPECT_EQ(s->gravity, GravityChoice{}) << gravity;
    return s->warning;
  };
  // In g, not m/s²: no place on the Earth has it.
  std::string w = load(R"({"mode": "value", "m_s2": 1.0})");
  EXPECT_NE(w.find("local gravity in " + path + " was not used"), std::string::npos) << w;
  EXPECT_NE(w.find("9.78 at the equator"), std::string::npos) << w;
  EXPECT_NE(w.find("standard g is assumed"), std::string::npos) << w;
  w = load(R"({"mode": "latitude", "latitude_deg": 123, "altitude_m": 0})");
  EXPECT_NE(w.find("between -90 and 90"), std::string::npos) << w;
  w = load(R"({"mode": "latitude", "latitude_deg": 50, "altitude_m": 20000})");
  EXPECT_NE(w.find("altitude must be between"), std::string::npos) << w;
  w = load(R"({"mode": "latitude", "latitude_deg": "fifty"})");
  EXPECT_NE(w.find("latitude_deg is not a number"), std::string::npos) << w;
  w = load(R"({"mode": "somewhere"})");
  EXPECT_NE(w.find("mode is not"), std::string::npos) << w;
  w = load(R"("60 N")");
  EXPECT_NE(w.find("not an object"), std::string::npos) << w;
  // Without the key (a file of an older app): not set, nothing to say.
  std::ofstream(path) << R"({"window_width": 1600})";
  const auto old = loadSettings(path);
  ASSERT_TRUE(old.ok());
  EXPECT_EQ(old->gravity, GravityChoice{});
  EXPECT_EQ(old->warning, "");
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
