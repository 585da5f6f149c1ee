// GUI tests: icocal-app runs on an Xvfb server of its own (Mesa llvmpipe) and the picture it writes
// is checked: the 12 markers in the captured colour where the camera math projects the targets, the
// heat map uniform once the icosahedron is complete (and not before), and shader failures that
// print the driver's log and fail.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <stb_image.h>

#include <Eigen/LU>

#include "core/capture/journal.hpp"
#include "core/model/design.hpp"
#include "tests/ui/x_server.hpp"
#include "ui/desktop/layout_check.hpp"
#include "ui/panels/sphere_view_style.hpp"
#include "ui/scene/camera.hpp"
#include "ui/scene/colour_scale.hpp"
#include "ui/scene/heat_map.hpp"

namespace icocal::ui {
namespace {

using testing::RunResult;

/// icocal-app with these arguments (split at spaces) on its own X server of this size.
RunResult runApp(const std::string& arguments, const std::string& screen = "1280x800") {
  std::vector<std::string> argv{ICOCAL_APP_PATH};
  std::istringstream words(arguments);
  for (std::string w; words >> w;) argv.push_back(w);
  return testing::runOnOwnServer(argv, screen + "x24", testing::appEnvironment());
}

std::filesystem::path tempDir(const char* name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("icocal_gui_" + std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  std::array<int, 3> at(float x, float y) const {
    const int xi = std::clamp(static_cast<int>(std::lround(x)), 0, width - 1);
    const int yi = std::clamp(static_cast<int>(std::lround(y)), 0, height - 1);
    const unsigned char* p = &rgb[3 * (static_cast<std::size_t>(yi) * width + xi)];
    return {p[0], p[1], p[2]};
  }
};

Image loadPng(const std::string& path) {
  Image img;
  int channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &img.width, &img.height, &channels, 3);
  if (data) {
    img.rgb.assign(data, data + static_cast<std::size_t>(img.width) * img.height * 3);
    stbi_image_free(data);
  }
  return img;
}

std::array<int, 3> bytes(const Rgb& c) {
  return {static_cast<int>(std::lround(c.r * 255)), static_cast<int>(std::lround(c.g * 255)),
          static_cast<int>(std::lround(c.b * 255))};
}

int distance(const std::array<int, 3>& a, const std::array<int, 3>& b) {
  return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
}

/// The sphere view's image rectangle, as the app prints it.
bool parseSphereView(const std::string& output, float& x, float& y, float& w, float& h) {
  const auto at = output.find("sphere view ");
  return at != std::string::npos &&
         std::sscanf(output.c_str() + at, "sphere view %f,%f %fx%f", &x, &y, &w, &h) == 4;
}

/// Directions spread evenly over the sphere (Fibonacci lattice).
std::vector<Vec3> evenDirections(int n) {
  std::vector<Vec3> d;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
    d.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return d;
}

/// Fraction of heat-map samples (front of the sphere, away from markers and the legend)
/// within tolerance of the colour of d = 9, and how many samples there were.
std::pair<double, int> uniformFraction(const Image& img, float ox, float oy, float w, float h) {
  const OrbitCamera camera;
  const glm::vec3 e = camera.eye();
  const Vec3 eye_dir = Vec3(e.x, e.y, e.z).normalized();
  const auto expected = bytes(ColourScale::at(0.05f));
  int samples = 0, uniform = 0;
  for (const Vec3& x : evenDirections(600)) {
    if (x.dot(eye_dir) < 0.45) continue;  // away from the limb
    const ScreenPoint p = camera.project(x, w, h);
    bool near_marker = false;
    for (const Vec3& t : icosahedronTargets()) {
      const ScreenPoint q = camera.project(t, w, h);
      near_marker = near_marker || std::hypot(p.x - q.x, p.y - q.y) < 26.0f;
    }
    if (near_marker) continue;
    if (p.y > h - 100 && p.x < 320) continue;  // the legend
    if (p.y < 26) continue;                    // the hint line
    ++samples;
    uniform += distance(img.at(ox + p.x, oy + p.y), expected) <= 40 ? 1 : 0;
  }
  return {samples > 0 ? static_cast<double>(uniform) / samples : 0.0, samples};
}

class GuiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(GuiTest, DemoTourShowsTwelveCapturedMarkersAndAUniformHeatMap) {
  const std::string png = (dir_ / "tour.png").string();
  const RunResult r = runApp("--screenshot " + png + " --demo-tour");
  ASSERT_EQ(r.status, 0) << r.output;
  float ox = 0, oy = 0, w = 0, h = 0;
  ASSERT_TRUE(parseSphereView(r.output, ox, oy, w, h)) << r.output;
  const Image img = loadPng(png);
  ASSERT_EQ(img.width, 1280);
  ASSERT_EQ(img.height, 800);

  const OrbitCamera camera;  // screenshots use the default view
  const auto captured = bytes(targetColour(TargetState::kCaptured));
  const auto pending = bytes(targetColour(TargetState::kPending));
  int front = 0;
  for (int i = 0; i < kTargetCount; ++i) {
    const ScreenPoint p = camera.project(icosahedronTargets()[i], w, h);
    const float cx = ox + p.x, cy = oy + p.y;
    int match = 0, total = 0;
    if (p.in_front) {
      ++front;
      // A ring between the number and the marker's outline.
      for (int a = 0; a < 16; ++a, ++total) {
        const double phi = 2 * M_PI * a / 16;
        const auto c = img.at(cx + 9.5f * std::cos(phi), cy + 9.5f * std::sin(phi));
        match += distance(c, captured) <= 40 ? 1 : 0;
      }
      EXPECT_GE(match, 10) << "front marker " << i + 1 << " at " << cx << "," << cy;
    } else {
      // Behind the sphere: the captured colour at kBackMarkerAlpha over the sphere around it.
      std::array<int, 3> around{0, 0, 0};
      for (int a = 0; a < 8; ++a) {
        const auto c =
            img.at(cx + 15.0f * std::cos(a * M_PI / 4), cy + 15.0f * std::sin(a * M_PI / 4));
        for (int k = 0; k < 3; ++k) around[k] += c[k];
      }
      std::array<int, 3> expected{}, expected_pending{};
      for (int k = 0; k < 3; ++k) {
        const double bg = around[k] / 8.0;
        expected[k] = static_cast<int>(
            std::lround(kBackMarkerAlpha * captured[k] + (1 - kBackMarkerAlpha) * bg));
        expected_pending[k] = static_cast<int>(
            std::lround(kBackMarkerAlpha * pending[k] + (1 - kBackMarkerAlpha) * bg));
      }
      int like_pending = 0;
      for (float radius : {5.5f, 6.5f})
        for (int a = 0; a < 16; ++a, ++total) {
          const double phi = 2 * M_PI * a / 16;
          const auto c = img.at(cx + radius * std::cos(phi), cy + radius * std::sin(phi));
          match += distance(c, expected) <= 35 ? 1 : 0;
          like_pending += distance(c, expected_pending) <= 35 ? 1 : 0;
        }
      EXPECT_GE(match, total * 4 / 10) << "back marker " << i + 1 << " at " << cx << "," << cy;
      EXPECT_GT(match, like_pending) << "back marker " << i + 1;
    }
  }
  EXPECT_GE(front, 3);
  EXPECT_LE(front, 9);

  const auto [fraction, samples] = uniformFraction(img, ox, oy, w, h);
  EXPECT_GE(samples, 40);
  EXPECT_GE(fraction, 0.9) << "the heat map is not uniform after the full icosahedron";
}

TEST_F(GuiTest, MidTourTheHeatMapShowsTheGaps) {
  // The same check must fail while poses are missing: it tells a gap from a uniform map.
  const std::string png = (dir_ / "mid.png").string();
  const RunResult r = runApp("--screenshot " + png + " --demo-tour --frames 45");
  ASSERT_EQ(r.status, 0) << r.output;
  float ox = 0, oy = 0, w = 0, h = 0;
  ASSERT_TRUE(parseSphereView(r.output, ox, oy, w, h)) << r.output;
  const Image img = loadPng(png);
  ASSERT_GT(img.width, 0);
  const auto [fraction, samples] = uniformFraction(img, ox, oy, w, h);
  EXPECT_GE(samples, 40);
  EXPECT_LT(fraction, 0.5);
}

TEST_F(GuiTest, ScreenshotHonoursTheSize) {
  const std::string png = (dir_ / "small.png").string();
  const RunResult r = runApp("--screenshot " + png + " --size 1024x700 --frames 3");
  ASSERT_EQ(r.status, 0) << r.output;
  const Image img = loadPng(png);
  EXPECT_EQ(img.width, 1024);
  EXPECT_EQ(img.height, 700);
  EXPECT_NE(runApp("--screenshot " + png + " --size 12x").status, 0);
}

/// The report's "text PANEL: ..." lines of one panel: what the screen shows there.
std::vector<std::string> reportText(const std::string& report, const std::string& panel) {
  std::ifstream in(report);
  std::vector<std::string> lines;
  const std::string prefix = "text " + panel + ": ";
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) lines.push_back(line.substr(prefix.size()));
  return lines;
}

/// Whether the lines show the text, also where it is wrapped over lines.
bool anyContains(const std::vector<std::string>& lines, const std::string& text) {
  std::string all;
  for (const std::string& l : lines) all += l + " ";
  return all.find(text) != std::string::npos;
}

// Issue 14 item 7: at 1024×700 texts overlapped and were cut, at 1920×1080 nothing scaled
// up. At each size the finished demo session is checked glyph by glyph
// (ui/desktop/layout_check.hpp): no panel hides content, no text leaves its panel or is cut, no two
// texts overlap.
TEST_F(GuiTest, NoTextIsCutOrOverlapsAtThreeWindowSizes) {
  for (const char* size : {"1024x700", "1280x800", "1920x1080"}) {
    const std::string png = (dir_ / (std::string(size) + ".png")).string();
    const std::string report = (dir_ / (std::string(size) + ".txt")).string();
    const RunResult r =
        runApp("--screenshot " + png + " --size " + size + " --demo-tour --layout-report " + report,
               "1920x1080");
    ASSERT_EQ(r.status, 0) << r.output;
    std::ifstream in(report);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str().rfind("layout ok", 0), 0u) << size << ":\n" << text.str();
    if (std::string(size) == "1920x1080") {  // text grows with the window
      EXPECT_NE(text.str().find("scale 1.35"), std::string::npos) << text.str();
    }
    // The full model of the demo's icosahedron: nothing held, so no "not calibrated" line.
    const std::vector<std::string> results = reportText(report, "Results");
    EXPECT_TRUE(anyContains(results, "Coverage")) << ::testing::PrintToString(results);
    EXPECT_FALSE(anyContains(results, "not calibrated")) << ::testing::PrintToString(results);
  }
}

// Issue 10: a 6-position calibration (each axis up and down twice, tilted under 5°) is fitted
// with the cross-axis terms held, and the Results panel says so on the screen.
TEST_F(GuiTest, ASixPositionSessionShowsTheCrossAxisTermsAreNotCalibrated) {
  const std::string journal = (dir_ / "six.jsonl").string();
  {
    SensorIdentity device;
    device.name = "six-position test";
    auto j = Journal::create(journal, device, SessionOptions{});
    ASSERT_TRUE(j.ok()) << j.error().message;
    const Mat3 s = Vec3(1.02, 0.98, 1.01).asDiagonal();
    const Vec3 o(0.02, -0.01, 0.03);
    for (int round = 0; round < 2; ++round)
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {1.0, -1.0}) {
          Vec3 a = Vec3::Zero();
          a(axis) = sign;
          a((axis + 1) % 3) = 0.03 * (round + 1);
          JournalEntry e;
          e.observation.mean = s.inverse() * a.normalized() - o;
          e.observation.covariance = Mat3::Identity() * 1.6e-7;
          e.observation.samples = 200;
          e.observation.t_start = 10.0 * (6 * round + 2 * axis + (sign > 0 ? 0 : 1));
          e.observation.t_end = e.observation.t_start + 2.0;
          ASSERT_TRUE((*j)->write(e).ok());
        }
  }
  const std::string png = (dir_ / "six.png").string(), report = (dir_ / "six.txt").string();
  const RunResult r = runApp("--screenshot " + png + " --journal " + journal +
                             " --source none --ephemeral --frames 5 --layout-report " + report);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<std::string> results = reportText(report, "Results");
  ASSERT_TRUE(anyContains(results, "Coverage")) << ::testing::PrintToString(results);
  EXPECT_TRUE(anyContains(results, "cross-axis terms not calibrated: add tilted poses"))
      << ::testing::PrintToString(results);
  EXPECT_TRUE(anyContains(results, "offset-scale-6")) << ::testing::PrintToString(results);
}

TEST(LayoutCheck, FindsOverlapsCutsAndHiddenContent) {
  FrameLayout f;
  f.width = 800;
  f.height = 600;
  f.panels.push_back({"A", Rect{0, 0, 400, 600}, 0, 0});
  f.panels.push_back({"B", Rect{400, 0, 400, 600}, 0, 0});
  // One word: neighbouring glyphs touch, that is fine.
  for (int i = 0; i < 5; ++i) f.glyphs.push_back({Rect{10.0f + 7 * i, 10, 8, 14}, 0, i, false});
  EXPECT_TRUE(checkLayout(f).empty());
  // Another text drawn over it.
  FrameLayout o = f;
  o.glyphs.push_back({Rect{12, 12, 8, 14}, 0, 40, false});
  ASSERT_FALSE(checkLayout(o).empty());
  for (const std::string& p : checkLayout(o)) EXPECT_NE(p.find("overlap"), std::string::npos);
  // A glyph cut by its clip rectangle, one outside its panel, content hidden below.
  FrameLayout c = f;
  c.glyphs.push_back({Rect{390, 40, 8, 14}, 0, 50, true});
  c.glyphs.push_back({Rect{395, 80, 20, 14}, 0, 60, false});
  c.panels[1].hidden_y = 120;
  const auto problems = checkLayout(c);
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_NE(problems[0].find("120 px"), std::string::npos);
  EXPECT_NE(problems[1].find("cut"), std::string::npos);
  EXPECT_NE(problems[2].find("leaves the panel"), std::string::npos);
}

TEST_F(GuiTest, BenchPrintsFrameTimeStatistics) {
  const RunResult r = runApp("--bench-frames 10 --demo-tour");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("frames 10"), std::string::npos) << r.output;
  for (const char* key : {"mean", "p95", "max", "ms", "llvmpipe"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
}

void copyShaders(const std::filesystem::path& to) {
  std::filesystem::create_directories(to);
  for (const auto& e : std::filesystem::directory_iterator(ICOCAL_SHADER_DIR))
    std::filesystem::copy_file(e.path(), to / e.path().filename());
}

void replaceInFile(const std::filesystem::path& file, const std::string& from,
                   const std::string& to) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
  std::ofstream(file, std::ios::trunc) << s;
}

TEST_F(GuiTest, TheShippedShadersCompileFromTheirFiles) {
  const std::string png = (dir_ / "ok.png").string();
  const RunResult r = runApp("--screenshot " + png + " --frames 2 --shader-dir " ICOCAL_SHADER_DIR);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(png));
}

TEST_F(GuiTest, AShaderCompileErrorPrintsTheLogAndFails) {
  const auto shaders = dir_ / "shaders";
  copyShaders(shaders);
  replaceInFile(shaders / "sphere.frag", "o_colour = vec4(", "o_colour = vec5(");
  const std::string png = (dir_ / "never.png").string();
  const RunResult r =
      runApp("--screenshot " + png + " --frames 2 --shader-dir " + shaders.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("sphere.frag failed to compile"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vec5"), std::string::npos)
      << "the driver's log is missing: " << r.output;
  EXPECT_FALSE(std::filesystem::exists(png));
}

TEST_F(GuiTest, AShaderLinkErrorPrintsTheLogAndFails) {
  const auto shaders = dir_ / "shaders";
  copyShaders(shaders);
  // Each stage compiles, but the fragment shader takes v_normal as a vec2 the vertex shader
  // writes as a vec3: only the link can tell.
  replaceInFile(shaders / "body.frag", "in vec3 v_normal;", "in vec2 v_normal;");
  replaceInFile(shaders / "body.frag", "normalize(v_normal)", "normalize(vec3(v_normal, 1.0))");
  const RunResult r = runApp("--screenshot " + (dir_ / "never.png").string() +
                             " --frames 2 --shader-dir " + shaders.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("failed to link"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("v_normal"), std::string::npos)
      << "the driver's log is missing: " << r.output;
}

TEST_F(GuiTest, AMissingShaderDirectorySaysWhatToDo) {
  const RunResult r = runApp("--screenshot x.png --frames 1 --shader-dir /nonexistent/shaders");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("cannot read shader /nonexistent/shaders/sphere.vert"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace icocal::ui
