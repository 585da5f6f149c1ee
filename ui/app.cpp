#include "ui/app.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <csignal>

#include <unistd.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <stb_image_write.h>

#include "ui/control/app_state.hpp"
#include "ui/control/capture_controller.hpp"
#include "ui/desktop/layout_check.hpp"
#include "ui/panels/input.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/embedded.hpp"
#include "ui/render/frame_stats.hpp"
#include "ui/render/gl.hpp"
#include "ui/render/gl_renderer.hpp"
#include "ui/render/theme.hpp"

namespace icocal::ui {

namespace {

using Clock = std::chrono::steady_clock;

/// Frames --bench-frames runs before it starts counting (shader JIT, font upload).
constexpr int kBenchWarmUpFrames = 10;

/// Set by SIGUSR1: write the next frame to --shot-dir.
volatile std::sig_atomic_t g_shot_requested = 0;

/// Set by GLFW callbacks: something happened that may change the picture.
struct InputFlag {
  bool changed = true;
};

void markChanged(GLFWwindow* w) {
  if (auto* flag = static_cast<InputFlag*>(glfwGetWindowUserPointer(w))) flag->changed = true;
}

void installChangeCallbacks(GLFWwindow* w) {
  // Installed before ImGui's, which chain to them.
  glfwSetCursorPosCallback(w, [](GLFWwindow* win, double, double) { markChanged(win); });
  glfwSetMouseButtonCallback(w, [](GLFWwindow* win, int, int, int) { markChanged(win); });
  glfwSetScrollCallback(w, [](GLFWwindow* win, double, double) { markChanged(win); });
  glfwSetKeyCallback(w, [](GLFWwindow* win, int, int, int, int) { markChanged(win); });
  glfwSetCharCallback(w, [](GLFWwindow* win, unsigned int) { markChanged(win); });
  glfwSetWindowFocusCallback(w, [](GLFWwindow* win, int) { markChanged(win); });
  glfwSetCursorEnterCallback(w, [](GLFWwindow* win, int) { markChanged(win); });
  glfwSetFramebufferSizeCallback(w, [](GLFWwindow* win, int, int) { markChanged(win); });
  glfwSetWindowRefreshCallback(w, [](GLFWwindow* win) { markChanged(win); });
}

double processCpuSeconds() {
  std::FILE* f = std::fopen("/proc/self/stat", "r");
  if (!f) return 0.0;
  char buffer[1024];
  const std::size_t n = std::fread(buffer, 1, sizeof buffer - 1, f);
  std::fclose(f);
  buffer[n] = '\0';
  // Fields after the command name (which is in parentheses): utime is field 14, stime 15.
  const char* p = std::strrchr(buffer, ')');
  if (!p) return 0.0;
  unsigned long utime = 0, stime = 0;
  if (std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &utime, &stime) !=
      2)
    return 0.0;
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

Status writeScreenshot(const std::string& path, int width, int height) {
  std::vector<unsigned char> pixels(static_cast<std::size_t>(width) * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  for (std::size_t i = 3; i < pixels.size(); i += 4) pixels[i] = 255;
  stbi_flip_vertically_on_write(1);
  if (stbi_write_png(path.c_str(), width, height, 4, pixels.data(), width * 4) == 0)
    return Error{"cannot write screenshot " + path + ": check that the directory exists"};
  return Ok{};
}

class App {
 public:
  explicit App(const AppOptions& options) : options_(options) {}
  ~App();
  int run();

 private:
  Status initialiseWindow();
  void loadSettings();
  void saveSettingsIfNeeded();
  void saveSettingsIfChanged();
  void trace();
  float scaleForWindow() const;
  void followWindowScale();
  void shotIfRequested();
  bool waitForEvents();
  void frame();
  std::optional<int> benchFrame(Clock::time_point frame_start);
  std::optional<int> screenshotFrame();
  bool idleReportDue();
  bool headless() const { return !options_.screenshot_path.empty() || options_.bench_frames > 0; }

  AppOptions options_;
  GLFWwindow* window_ = nullptr;
  bool imgui_ready_ = false;
  InputFlag input_;
  std::unique_ptr<GlRenderer> renderer_;
  std::vector<std::unique_ptr<Panel>> panels_;
  AppState state_;
  std::unique_ptr<CaptureController> capture_;
  std::string settings_path_;
  Clock::time_point start_ = Clock::now();
  Clock::time_point next_frame_ = Clock::now();
  int settle_frames_ = 3;
  int frames_ = 0;
  FrameStats stats_;
  double idle_cpu_start_ = -1.0;
  double bench_cpu_start_ = 0.0;
  Clock::time_point idle_start_;
  int idle_frames_start_ = 0;
  std::string saved_settings_;  ///< the settings text last written
  Clock::time_point settings_checked_ = Clock::now();
  // --trace: what was printed last.
  std::string traced_notice_;
  std::vector<std::pair<std::string, Rect>> traced_probes_;
  std::map<std::string, std::string> traced_texts_;
  std::size_t traced_poses_ = ~std::size_t{0};
  std::string traced_arcball_;
  double traced_verify_t_ = -1.0;
  int shots_ = 0;
  FrameLayout layout_;
  float base_scale_ = 1.0f;  ///< the monitor's content scale (or the setting)
};

App::~App() {
  panels_.clear();
  capture_.reset();
  renderer_.reset();
  if (imgui_ready_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

void App::loadSettings() {
  if (options_.ephemeral) return;
  const std::string dir = options_.config_dir.empty() ? configDirectory() : options_.config_dir;
  settings_path_ = dir + "/settings.json";
  auto loaded = icocal::ui::loadSettings(settings_path_);
  if (loaded) {
    state_.settings = *loaded;
    state_.show_guide = !state_.settings.first_run_guide_done;
    if (!state_.settings.warning.empty()) {
      std::fprintf(stderr, "icocal-app: %s\n", state_.settings.warning.c_str());
      state_.say(state_.settings.warning, 20.0);
    }
  } else {
    std::fprintf(stderr, "icocal-app: %s\n", loaded.error().message.c_str());
    state_.notice = loaded.error().message;
  }
}

void App::saveSettingsIfNeeded() {
  if (settings_path_.empty() || window_ == nullptr) return;
  Settings& s = state_.settings;
  glfwGetWindowSize(window_, &s.window_width, &s.window_height);
  glfwGetWindowPos(window_, &s.window_x, &s.window_y);
  if (auto st = saveSettings(s, settings_path_); !st)
    std::fprintf(stderr, "icocal-app: %s\n", st.error().message.c_str());
  saved_settings_ = settingsText(s);
}

void App::saveSettingsIfChanged() {
  // Written when they change (checked twice a second), not only on a clean quit: after a
  // crash or a kill the window, the guide and the choices come back as they were.
  if (settings_path_.empty() || window_ == nullptr) return;
  const auto now = Clock::now();
  if (now - settings_checked_ < std::chrono::milliseconds(500)) return;
  settings_checked_ = now;
  Settings& s = state_.settings;
  glfwGetWindowSize(window_, &s.window_width, &s.window_height);
  glfwGetWindowPos(window_, &s.window_x, &s.window_y);
  if (settingsText(s) != saved_settings_) saveSettingsIfNeeded();
}

float App::scaleForWindow() const {
  // Text and spacing follow the window as well as the monitor: a window of 1280 × 800 logical
  // pixels is the design size; smaller ones shrink to 0.8, larger ones grow (up to 3×, 4K).
  int w = 0, h = 0;
  glfwGetWindowSize(window_, &w, &h);
  if (w <= 0 || h <= 0) return base_scale_;
  const float fit =
      std::clamp(std::min(w / base_scale_ / 1280.0f, h / base_scale_ / 800.0f), 0.8f, 3.0f);
  return std::round(base_scale_ * fit * 20.0f) / 20.0f;  // steps of 5 %: no churn on resize
}

void App::followWindowScale() {
  const float wanted = scaleForWindow();
  if (std::abs(wanted - state_.scale) < 0.01f) return;
  state_.scale = wanted;
  ImGui::GetStyle() = ImGuiStyle();
  applyTheme(wanted);
  ImGui::GetIO().Fonts->Clear();
  loadFonts(wanted);
  ImGui_ImplOpenGL3_DestroyFontsTexture();
  ImGui_ImplOpenGL3_CreateFontsTexture();
}

void App::trace() {
  if (!options_.trace) return;
  if (state_.notice != traced_notice_) {
    traced_notice_ = state_.notice;
    if (!traced_notice_.empty()) std::printf("notice %s\n", traced_notice_.c_str());
  }
  for (const auto& [name, r] : state_.probes) {
    bool same = false;
    for (const auto& [n, q] : traced_probes_)
      same = same || (n == name && q.x == r.x && q.y == r.y && q.w == r.w && q.h == r.h);
    if (!same) std::printf("rect %s %.0f %.0f %.0f %.0f\n", name.c_str(), r.x, r.y, r.w, r.h);
  }
  traced_probes_ = state_.probes;
  for (const auto& [name, text] : state_.texts) {
    std::string& last = traced_texts_[name];
    if (text != last) std::printf("text %s %s\n", name.c_str(), text.c_str());
    last = text;
  }
  if (state_.hand.held || state_.hand.touring) {
    char arcball[96];
    std::snprintf(arcball, sizeof arcball, "arcball %.3f %.3f %.3f", state_.hand.centre.x,
                  state_.hand.centre.y, state_.hand.radius);
    if (arcball != traced_arcball_) {
      traced_arcball_ = arcball;
      std::printf("%s\n", arcball);
    }
  }
  const std::size_t poses = state_.snapshot.poses.size();
  if (poses != traced_poses_) {
    traced_poses_ = poses;
    std::printf("poses %zu", poses);
    for (std::size_t k = 0; k < state_.snapshot.target_captured.size(); ++k)
      if (state_.snapshot.target_captured[k]) std::printf(" %zu", k + 1);  // targets captured
    std::printf("\n");
  }
  if (state_.loaded && std::isfinite(state_.loaded->live_norm_g) &&
      state_.time_s - traced_verify_t_ >= 0.5) {
    traced_verify_t_ = state_.time_s;
    std::printf("verify %.5f\n", state_.loaded->live_norm_g);
  }
  std::fflush(stdout);
}

void App::shotIfRequested() {
  if (!g_shot_requested || options_.shot_dir.empty()) return;
  g_shot_requested = 0;
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  const std::string path = options_.shot_dir + "/shot-" + std::to_string(++shots_) + ".png";
  if (auto st = writeScreenshot(path, w, h); !st)
    std::fprintf(stderr, "icocal-app: %s\n", st.error().message.c_str());
  else
    std::printf("screenshot %s\n", path.c_str());
  std::fflush(stdout);
}

Status App::initialiseWindow() {
  glfwSetErrorCallback([](int code, const char* text) {
    std::fprintf(stderr, "icocal-app: GLFW error %d: %s\n", code, text);
  });
  if (!glfwInit())
    return Error{"cannot open a window: no display (set DISPLAY, or run under xvfb-run)"};
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GL_TRUE);
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE);
  int width = state_.settings.window_width, height = state_.settings.window_height;
  if (headless()) {
    width = options_.width;
    height = options_.height;
    glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
    glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_FALSE);
  }
  window_ = glfwCreateWindow(width, height, "icocal \xe2\x80\x94 accelerometer calibration",
                             nullptr, nullptr);
  if (!window_) return Error{"cannot create an OpenGL 3.3 core window: the driver lacks GL 3.3"};
  if (!headless() && state_.settings.window_x >= 0 && state_.settings.window_y >= 0)
    glfwSetWindowPos(window_, state_.settings.window_x, state_.settings.window_y);
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(headless() ? 0 : 1);
  glfwSetWindowUserPointer(window_, &input_);
  installChangeCallbacks(window_);

  float xscale = 1.0f, yscale = 1.0f;
  glfwGetWindowContentScale(window_, &xscale, &yscale);
  state_.scale =
      state_.settings.ui_scale > 0.0f ? state_.settings.ui_scale : std::max(xscale, 1.0f);
  if (headless()) state_.scale = 1.0f;
  base_scale_ = state_.scale;
  state_.scale = scaleForWindow();

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // the layout lives in settings.json
  applyTheme(state_.scale);
  loadFonts(state_.scale);
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  imgui_ready_ = true;

  ShaderSources sources{options_.shader_dir};
  const auto mesh_text = embeddedFile("assets/meshes/wearable.obj");
  if (!mesh_text) return Error{"the body mesh is not embedded: rebuild icocal_ui"};
  auto mesh = parseObj(*mesh_text);
  if (!mesh) return Error{"assets/meshes/wearable.obj: " + mesh.error().message};
  auto renderer = GlRenderer::create(sources, *mesh, options_.msaa_samples);
  if (!renderer) return renderer.error();
  renderer_ = std::move(*renderer);
  panels_ = makePanels(*renderer_);
  return Ok{};
}

bool App::waitForEvents() {
  // Idle when nothing changes: block until input arrives (waking every 2 s to look for newly
  // plugged devices); while streaming or animating, wake at ~60 frames a second. A few frames
  // are drawn after each change so ImGui settles (hover, popups).
  if (headless()) {
    glfwPollEvents();
    return true;
  }
  const bool busy = input_.changed || state_.animating || capture_->streaming();
  if (busy) {
    const double wait = std::chrono::duration<double>(next_frame_ - Clock::now()).count();
    if (wait > 0)
      glfwWaitEventsTimeout(wait);
    else
      glfwPollEvents();
    next_frame_ = Clock::now() + std::chrono::microseconds(16667);
    settle_frames_ = 3;
    return true;
  }
  if (settle_frames_ > 0) {
    --settle_frames_;
    glfwPollEvents();
    return true;
  }
  if (idleReportDue()) state_.quit = true;
  glfwWaitEventsTimeout(options_.idle_report_s > 0 ? 0.25 : 2.0);
  // A shot asked for by SIGUSR1 needs a frame even when nothing else changed (idle app).
  const bool changed = input_.changed || capture_->poll(state_) || g_shot_requested != 0;
  if (changed) settle_frames_ = 3;
  return changed;
}

void App::frame() {
  input_.changed = false;
  state_.animating = false;
  state_.time_s = std::chrono::duration<double>(Clock::now() - start_).count();
  capture_->poll(state_);  // hot-plug: the source list refreshes every 2 s, streaming or not
  capture_->update(state_);
  followWindowScale();
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  state_.probes.clear();
  state_.texts.clear();
  framePanels().clear();
  collectShortcuts(state_);
  const ImGuiIO& io = ImGui::GetIO();
  state_.layout = computeLayout(io.DisplaySize.x, io.DisplaySize.y, ImGui::GetFrameHeight(),
                                state_.scale, state_.settings);
  for (auto& panel : panels_) panel->draw(state_);
  capture_->apply(state_);
  trace();
  ImGui::Render();
  if (!options_.layout_report.empty()) layout_ = collectLayout(framePanels());
  int fb_w = 0, fb_h = 0;
  glfwGetFramebufferSize(window_, &fb_w, &fb_h);
  glViewport(0, 0, fb_w, fb_h);
  // The panels' colour everywhere (one full clear is cheap), then the window's background in
  // the gaps between panels only, then the 3D views as blits, then ImGui on top.
  glClearColor(kPanelBackground[0], kPanelBackground[1], kPanelBackground[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  const float sx = io.DisplayFramebufferScale.x, sy = io.DisplayFramebufferScale.y;
  auto toPixels = [&](const Rect& r, int& x, int& y, int& w, int& h) {
    // From the edges, so that rectangles that touch in window units touch in pixels.
    x = static_cast<int>(r.x * sx);
    w = static_cast<int>((r.x + r.w) * sx) - x;
    y = fb_h - static_cast<int>((r.y + r.h) * sy);
    h = fb_h - static_cast<int>(r.y * sy) - y;
  };
  const Layout& l = state_.layout;
  glEnable(GL_SCISSOR_TEST);
  glClearColor(kWindowBackground[0], kWindowBackground[1], kWindowBackground[2], 1.0f);
  for (const Rect& r : uncoveredRects({0, 0, io.DisplaySize.x, io.DisplaySize.y},
                                      {l.device_panel, l.capture_panel, l.sphere_view,
                                       l.device_view, l.results_panel, l.export_panel})) {
    int x, y, w, h;
    toPixels(r, x, y, w, h);
    glScissor(x, y, w, h);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  glDisable(GL_SCISSOR_TEST);
  for (const ViewBlit& b : state_.view_blits) {
    // Pixel for pixel from the view's top-left corner: the image was drawn at the view's size
    // in pixels, and a multisampled image (the device view) resolves only at its own size.
    int x, y, w, h;
    toPixels(b.rect, x, y, w, h);
    const int top = y + h;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, b.framebuffer);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, b.width, b.height, x, top - b.height, x + b.width, top,
                      GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  state_.view_blits.clear();
  // Drain the pipeline before ImGui's pass. On Mesa's llvmpipe, the software renderer this app
  // is measured on, ImGui's buffer uploads otherwise wait on the views' draws and blits in a
  // slower way: the frame's p95 went from 15 ms to 9.5 ms and its CPU time from 16 to 13.8 ms
  // (docs/gui.md). On a GPU the wait is a few microseconds.
  glFinish();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

std::optional<int> App::benchFrame(Clock::time_point frame_start) {
  // A frame's time runs from the start of its work to the end of its swap, with the GL
  // pipeline drained: what a user waits for between two pictures.
  glFinish();
  if (frames_ > kBenchWarmUpFrames)
    stats_.add(std::chrono::duration<double, std::milli>(Clock::now() - frame_start).count());
  if (frames_ == kBenchWarmUpFrames) bench_cpu_start_ = processCpuSeconds();
  if (frames_ < options_.bench_frames + kBenchWarmUpFrames) return std::nullopt;
  // CPU time of the whole process (UI thread and llvmpipe's threads) per frame: unlike wall
  // time, it does not grow when other programs load the machine. The first frames compile
  // shaders (JIT) and upload fonts: not counted.
  const double cpu_ms =
      1e3 * (processCpuSeconds() - bench_cpu_start_) / std::max(options_.bench_frames, 1);
  std::printf("bench %dx%d, %s: %s  cpu %.2f ms/frame\n", options_.width, options_.height,
              reinterpret_cast<const char*>(glGetString(GL_RENDERER)), stats_.summary().c_str(),
              cpu_ms);
  return 0;
}

std::optional<int> App::screenshotFrame() {
  const bool done =
      options_.frames > 0 ? frames_ >= options_.frames : capture_->demoFinished() && frames_ > 3;
  if (!done && frames_ <= 200000) return std::nullopt;
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  if (auto st = writeScreenshot(options_.screenshot_path, w, h); !st) {
    std::fprintf(stderr, "icocal-app: %s\n", st.error().message.c_str());
    return 1;
  }
  std::printf("screenshot %s (%dx%d, %d frames)\n", options_.screenshot_path.c_str(), w, h,
              frames_);
  if (!options_.layout_report.empty()) {
    std::FILE* out = std::fopen(options_.layout_report.c_str(), "w");
    if (!out) {
      std::fprintf(stderr, "icocal-app: cannot write %s\n", options_.layout_report.c_str());
      return 1;
    }
    const auto problems = checkLayout(layout_);
    for (const std::string& p : problems) std::fprintf(out, "problem %s\n", p.c_str());
    if (problems.empty())
      std::fprintf(out, "layout ok: %zu glyphs in %zu panels, scale %.2f\n", layout_.glyphs.size(),
                   layout_.panels.size(), state_.scale);
    // What each panel shows, for tests that read the screen ("text Results: ...").
    for (std::size_t p = 0; p < layout_.panels.size(); ++p)
      for (const std::string& line : panelText(layout_, static_cast<int>(p)))
        std::fprintf(out, "text %s: %s\n", layout_.panels[p].name.c_str(), line.c_str());
    std::fclose(out);
  }
  // Where the sphere view's image is, so a test can find the markers with the camera math.
  const Rect& v = state_.sphere_image_rect;
  std::printf("sphere view %.0f,%.0f %.0fx%.0f\n", v.x, v.y, v.w, v.h);
  return 0;
}

bool App::idleReportDue() {
  // --idle-report S: once the app has settled and nothing streams, measure the process's CPU
  // time over S seconds of idling from /proc/self/stat.
  if (options_.idle_report_s <= 0) return false;
  if (idle_cpu_start_ < 0) {
    idle_cpu_start_ = processCpuSeconds();
    idle_start_ = Clock::now();
    idle_frames_start_ = frames_;
    return false;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - idle_start_).count();
  if (wall < options_.idle_report_s) return false;
  const double cpu = processCpuSeconds() - idle_cpu_start_;
  std::printf("idle %.1f s: cpu %.3f s (%.2f %% of one core), %d frames drawn\n", wall, cpu,
              100.0 * cpu / wall, frames_ - idle_frames_start_);
  return true;
}

int App::run() {
  loadSettings();
  if (auto st = initialiseWindow(); !st) {
    std::fprintf(stderr, "icocal-app: %s\n", st.error().message.c_str());
    return 1;
  }
  if (!options_.shot_dir.empty()) std::signal(SIGUSR1, [](int) { g_shot_requested = 1; });
  if (!settings_path_.empty()) saved_settings_ = settingsText(state_.settings);
  capture_ = std::make_unique<CaptureController>(options_, state_);
  if (auto st = capture_->start(state_); !st) {
    std::fprintf(stderr, "icocal-app: %s\n", st.error().message.c_str());
    if (headless()) return 1;
  }
  while (!glfwWindowShouldClose(window_) && !state_.quit) {
    if (!waitForEvents()) continue;  // idles here while nothing changes
    const auto t0 = Clock::now();
    frame();
    ++frames_;
    // The headless modes: a screenshot reads the back buffer before the swap, the frame-time
    // benchmark counts the swap.
    if (!options_.screenshot_path.empty())
      if (auto exit_status = screenshotFrame()) return *exit_status;
    shotIfRequested();
    glfwSwapBuffers(window_);
    saveSettingsIfChanged();
    if (options_.bench_frames > 0)
      if (auto exit_status = benchFrame(t0)) return *exit_status;
  }
  saveSettingsIfNeeded();
  return 0;
}

}  // namespace

int runApp(const AppOptions& options) {
  App app(options);
  return app.run();
}

}  // namespace icocal::ui
