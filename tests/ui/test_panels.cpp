// The panels drawn by ImGui without a GPU: a recording mock stands in for the GL renderer,
// the key presses come through ImGui's IO as the GLFW backend would deliver them.
#include <unistd.h>

#include <filesystem>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/LU>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "core/files/calibration_file.hpp"
#include "core/model/fit.hpp"
#include "ui/control/capture_controller.hpp"
#include "ui/desktop/layout_check.hpp"
#include "ui/panels/input.hpp"
#include "ui/panels/panels.hpp"
#include "ui/render/overlay.hpp"
#include "ui/render/theme.hpp"
#include "ui/scene/renderer.hpp"

namespace icocal::ui {
namespace {

class RecordingRenderer final : public Renderer {
 public:
  struct SphereCall {
    SphereScene scene;
    OrbitCamera camera;
    int width, height;
    std::uint64_t overlay_fingerprint;  // the overlay is redrawn every frame: kept at the call
    int overlay_vertices;
  };
  std::vector<SphereCall> sphere_calls;
  std::vector<DeviceScene> device_calls;

  RenderedImage renderSphere(const SphereScene& scene, const OrbitCamera& camera, int width,
                             int height) override {
    const bool baked = scene.overlay != nullptr;
    sphere_calls.push_back({scene, camera, width, height, baked ? scene.overlay->fingerprint() : 0,
                            baked ? scene.overlay->drawData({1, 1})->TotalVtxCount : 0});
    return {1, 11, width, height};
  }
  RenderedImage renderDevice(const DeviceScene& scene, int width, int height) override {
    device_calls.push_back(scene);
    return {2, 12, width, height};
  }
};

class PanelsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = ImVec2(1280, 800);
    io.DeltaTime = 1.0f / 60.0f;
    for (int k = 0; k < ImGuiKey_COUNT; ++k) io.KeyMap[k] = -1;
    io.KeyMap[ImGuiKey_Space] = GLFW_KEY_SPACE;
    io.KeyMap[ImGuiKey_Backspace] = GLFW_KEY_BACKSPACE;
    applyTheme(1.0f);
    loadFonts(1.0f);
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);
    io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(1));
    panels_ = makePanels(renderer_);
  }
  void TearDown() override {
    panels_.clear();
    ImGui::DestroyContext();
  }
  /// One frame as App::frame() runs it, without GL.
  void frame(AppState& s, CaptureController& c) {
    c.update(s);
    ImGui::NewFrame();
    collectShortcuts(s);
    s.layout = computeLayout(1280, 800, ImGui::GetFrameHeight(), 1.0f, s.settings);
    for (auto& p : panels_) p->draw(s);
    c.apply(s);
    ImGui::Render();
    s.view_blits.clear();
  }

  RecordingRenderer renderer_;
  std::vector<std::unique_ptr<Panel>> panels_;
};

AppOptions demoOptions() {
  AppOptions o;
  o.demo_tour = true;
  o.ephemeral = true;
  o.demo_samples_per_frame = 50;
  return o;
}

TEST_F(PanelsTest, EveryPanelIsListedOnce) {
  std::vector<std::string> titles;
  for (const auto& p : panels_) titles.push_back(p->title());
  for (const char* t : {"Device", "Capture", "Results", "Export", "Sphere of gravity directions",
                        "How to hold the sensor", "Menu", "Guide", "Local gravity"})
    EXPECT_EQ(std::count(titles.begin(), titles.end(), t), 1) << t;
}

TEST_F(PanelsTest, ViewsHandTheRendererWhatToDraw) {
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  while (s.snapshot.poses.size() < 3) frame(s, c);
  renderer_.sphere_calls.clear();
  renderer_.device_calls.clear();
  frame(s, c);
  ASSERT_EQ(renderer_.sphere_calls.size(), 1u);
  const auto& call = renderer_.sphere_calls[0];
  EXPECT_EQ(call.scene.heat.mode, HeatMap::Mode::kCoverage);
  EXPECT_EQ(call.scene.heat.poses.size(), 3u);
  EXPECT_EQ(call.scene.heat_revision, s.heat_revision);
  EXPECT_FALSE(call.camera.moved());
  EXPECT_NEAR(call.width, s.layout.sphere_view.w, 1.0);
  // The device view: the live body and the ghost at the next target.
  ASSERT_EQ(renderer_.device_calls.size(), 1u);
  ASSERT_EQ(renderer_.device_calls[0].bodies.size(), 2u);
  EXPECT_EQ(renderer_.device_calls[0].bodies[0].alpha, 1.0f);
  EXPECT_LT(renderer_.device_calls[0].bodies[1].alpha, 1.0f);
  const Vec3 target = icosahedronTargets()[*s.snapshot.next_target];
  EXPECT_NEAR((renderer_.device_calls[0].bodies[1].body_to_world * target - Vec3::UnitZ()).norm(),
              0, 1e-9);
}

TEST_F(PanelsTest, TheSphereImageChangesWithTheCapturesNotWithTheLiveDirection) {
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  while (s.snapshot.poses.size() < 2) frame(s, c);
  // Two frames with the same poses but the sensor moving: the markers, dots and legend baked
  // into the image are the same, so the renderer can keep its image.
  frame(s, c);
  const Vec3 live_before = *s.sphere.live;
  const std::size_t poses = s.snapshot.poses.size();
  frame(s, c);
  ASSERT_EQ(s.snapshot.poses.size(), poses);
  EXPECT_GT((*s.sphere.live - live_before).norm(), 0.0);
  const auto& calls = renderer_.sphere_calls;
  ASSERT_GE(calls.size(), 2u);
  EXPECT_GT(calls.back().overlay_vertices, 500);  // 12 markers with their numbers, the legend
  EXPECT_EQ(calls[calls.size() - 1].overlay_fingerprint,
            calls[calls.size() - 2].overlay_fingerprint);
  // A capture changes a marker's colour, and so the fingerprint.
  while (s.snapshot.poses.size() == poses) frame(s, c);
  frame(s, c);
  EXPECT_NE(calls.back().overlay_fingerprint, calls[calls.size() - 3].overlay_fingerprint);
}

TEST_F(PanelsTest, SpaceAndBackspaceGoThroughTheShortcutTable) {
  AppState s;
  s.settings.auto_capture = false;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  s.request(Action::kSetAutoCapture, {}, 0);
  c.apply(s);
  while (s.snapshot.stillness.state != StillState::kStill) frame(s, c);
  ImGuiIO& io = ImGui::GetIO();
  io.KeysDown[GLFW_KEY_SPACE] = true;
  frame(s, c);
  io.KeysDown[GLFW_KEY_SPACE] = false;
  frame(s, c);
  ASSERT_EQ(s.snapshot.poses.size(), 1u);
  io.KeysDown[GLFW_KEY_BACKSPACE] = true;
  frame(s, c);
  io.KeysDown[GLFW_KEY_BACKSPACE] = false;
  frame(s, c);
  EXPECT_TRUE(s.snapshot.poses.empty());
}

TEST_F(PanelsTest, AFullTourDrawsWithoutErrorsAndKeepsTheCameraUntouched) {
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  int frames = 0;
  while (!c.demoFinished() && frames < 1000) {
    frame(s, c);
    ++frames;
  }
  frame(s, c);
  EXPECT_TRUE(c.demoFinished());
  EXPECT_EQ(s.snapshot.poses.size(), 12u);
  EXPECT_EQ(renderer_.sphere_calls.back().scene.heat.mode, HeatMap::Mode::kPredictionVariance);
  EXPECT_GT(ImGui::GetDrawData()->TotalVtxCount, 1000);
}

/// A 6-position calibration repeated: each axis up and down twice, tilted under 5°.
std::vector<Observation> sixPositionObservations() {
  const Calibration truth{Mat3(Vec3(1.02, 0.98, 1.01).asDiagonal()), Vec3(0.02, -0.01, 0.03)};
  std::vector<Observation> obs;
  for (int round = 0; round < 2; ++round)
    for (int axis = 0; axis < 3; ++axis)
      for (double sign : {1.0, -1.0}) {
        Vec3 a = Vec3::Zero();
        a(axis) = sign;
        a((axis + 1) % 3) = 0.03 * (round + 1);  // 1.7° and 3.4° off the axis
        a.normalize();
        Observation o;
        o.mean = truth.S.inverse() * a - truth.O;
        o.covariance = Mat3::Identity() * 1.6e-7;
        o.samples = 200;
        obs.push_back(o);
      }
  return obs;
}

/// The lines the Results panel shows for a snapshot, read back from the glyphs drawn.
std::vector<std::string> resultsText(AppState& s, const std::vector<std::unique_ptr<Panel>>& ps) {
  ImGui::NewFrame();
  s.layout = computeLayout(1280, 800, ImGui::GetFrameHeight(), 1.0f, s.settings);
  for (const auto& p : ps)
    if (std::string(p->title()) == "Results") p->draw(s);
  ImGui::Render();
  return panelText(collectLayout({PanelBox{"Results", s.layout.results_panel}}), 0);
}

/// Whether the lines show the text, also where it is wrapped over lines.
bool shows(const std::vector<std::string>& lines, const std::string& text) {
  std::string all;
  for (const std::string& l : lines) all += l + " ";
  return all.find(text) != std::string::npos;
}

TEST_F(PanelsTest, ResultsSayWhenTheCrossAxisTermsAreNotCalibrated) {
  const std::vector<Observation> six = sixPositionObservations();
  auto fit = fitCalibration(six);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  ASSERT_EQ(fit->model, "offset-scale-6");
  AppState s;
  s.snapshot.fit = *fit;
  std::vector<std::string> lines = resultsText(s, panels_);
  ASSERT_TRUE(shows(lines, "Coverage")) << ::testing::PrintToString(lines);
  EXPECT_TRUE(shows(lines, "cross-axis terms not calibrated: add tilted poses"))
      << ::testing::PrintToString(lines);
  EXPECT_TRUE(shows(lines, "offset-scale-6")) << ::testing::PrintToString(lines);
  // The full model from the icosahedron says nothing of the kind.
  std::vector<Observation> ico;
  for (const Vec3& t : icosahedronTargets()) {
    Observation o;
    o.mean = t;
    o.covariance = Mat3::Identity() * 1.6e-7;
    o.samples = 200;
    ico.push_back(o);
  }
  auto full = fitCalibration(ico);
  ASSERT_TRUE(full.ok()) << full.error().message;
  s.snapshot.fit = *full;
  lines = resultsText(s, panels_);
  ASSERT_TRUE(shows(lines, "Coverage")) << ::testing::PrintToString(lines);
  EXPECT_FALSE(shows(lines, "not calibrated")) << ::testing::PrintToString(lines);
}

/// The line the Results panel drew under `name` this frame ("" when none).
std::string drawnText(const AppState& s, const std::string& name) {
  for (const auto& [n, text] : s.texts)
    if (n == name) return text;
  return "";
}

// Issue 10: the app shows the local gravity in Results and records it in the file it saves, the
// same line `icocal info` prints for that file.
TEST_F(PanelsTest, ResultsShowTheLocalGravityAndTheSavedFileRecordsIt) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("icocal_ui_gravity_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  frame(s, c);
  EXPECT_EQ(drawnText(s, "results_gravity"),
            "not set: standard g assumed (9.80665 m/s²); output in units of local g (give the "
            "latitude or the local gravity when calibrating)");
  EXPECT_EQ(drawnText(s, "results_gravity_shown"), "Local gravity not set: standard g assumed");
  EXPECT_TRUE(shows(resultsText(s, panels_), "Local gravity not set: standard g assumed"));
  while (!s.snapshot.fit || s.snapshot.poses.size() < 12) {
    s.texts.clear();
    frame(s, c);
  }
  s.settings.gravity = {GravityChoice::Mode::kLatitude, kStandardGravity, 47.3769, 408.0};
  s.texts.clear();
  frame(s, c);
  const std::string line = drawnText(s, "results_gravity");
  EXPECT_EQ(line,
            "9.80709 m/s² (WGS-84 normal gravity at latitude 47.3769°, altitude 408 m); "
            "output in units of local g");
  // On screen one line (the value); the whole line is its tooltip.
  EXPECT_EQ(drawnText(s, "results_gravity_shown"), "Local gravity 9.80709 m/s²");
  EXPECT_TRUE(shows(resultsText(s, panels_), "Local gravity 9.80709 m/s²"));
  const std::string saved = (dir / "zurich.icocal.json").string();
  s.request(Action::kExport, saved, static_cast<int>(ExportFormat::kCalibrationFile));
  c.apply(s);
  ASSERT_TRUE(s.export_ok) << s.export_message;
  const auto file = readCalibrationFile(saved);
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_TRUE(file->gravity_recorded);
  EXPECT_TRUE(file->gravity.set);
  EXPECT_EQ(file->gravity.g_m_s2, *localGravity(47.3769, 408.0));
  EXPECT_EQ(file->gravity.source, "WGS-84 normal gravity at latitude 47.3769°, altitude 408 m");
  EXPECT_FALSE(file->gravity.output_in_standard_g);
  EXPECT_EQ(gravityText(*file), line);  // what `icocal info` and the report say of it
  // Not set again: the next file says so too.
  s.settings.gravity = GravityChoice{};
  s.texts.clear();
  frame(s, c);
  s.request(Action::kExport, saved, static_cast<int>(ExportFormat::kCalibrationFile));
  c.apply(s);
  const auto unset = readCalibrationFile(saved);
  ASSERT_TRUE(unset.ok()) << unset.error().message;
  EXPECT_FALSE(unset->gravity.set);
  EXPECT_EQ(gravityText(*unset), drawnText(s, "results_gravity"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace icocal::ui
