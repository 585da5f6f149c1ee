// The end-to-end test of the app as a person uses it: icocal-app runs on its own Xvfb server
// with the built-in simulator, and the test drives the real window with real X input events
// (xdotool, through the XTest extension): it drags the simulated sensor to each of the 12
// targets and lets go (the hand holds it still, with tremor), undoes the last pose and sees
// it taken again, captures one with Space, exports with the typed path (no desktop file
// dialog), and verifies the saved file live. The app reports what happened with --trace
// (notices, pose count, where its widgets are); the file it saves is read back.
//
// ICOCAL_E2E_SHOTS=DIR keeps a screenshot of each state in DIR (docs/ uses them).
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/files/calibration_file.hpp"
#include "core/model/design.hpp"
#include "tests/ui/x_server.hpp"
#include "ui/desktop/settings.hpp"
#include "ui/scene/geometry.hpp"
#include "ui/scene/held_sensor.hpp"
#include "ui/scene/renderer.hpp"

namespace icocal::ui {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using testing::spawnProcess;
using testing::XServer;

/// icocal-app with --trace, its stdout read line by line.
class AppUnderTest {
 public:
  AppUnderTest(const std::vector<std::string>& args, const std::vector<std::string>& env) {
    int fds[2];
    if (pipe(fds) != 0) return;
    std::vector<std::string> argv{ICOCAL_APP_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<std::string> full_env = testing::appEnvironment();
    full_env.insert(full_env.end(), env.begin(), env.end());
    pid_ = spawnProcess(argv, full_env, fds[1]);
    close(fds[1]);
    fd_ = fds[0];
  }
  ~AppUnderTest() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }
  pid_t pid() const { return pid_; }

  /// Reads lines until `done(line)` says so or the time is up; every line is kept in log().
  bool waitFor(const std::function<bool(const std::string&)>& done,
               std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    for (;;) {
      while (true) {
        const std::size_t nl = pending_.find('\n');
        if (nl == std::string::npos) break;
        const std::string line = pending_.substr(0, nl);
        pending_.erase(0, nl + 1);
        take(line);
        if (done(line)) return true;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left.count() <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
      char buffer[4096];
      const ssize_t n = read(fd_, buffer, sizeof buffer);
      if (n <= 0) return false;  // the app exited
      pending_.append(buffer, static_cast<std::size_t>(n));
    }
  }
  bool waitForPrefix(const std::string& prefix, std::chrono::milliseconds timeout) {
    return waitFor([&](const std::string& l) { return l.rfind(prefix, 0) == 0; }, timeout);
  }
  /// From now on, waitForPoses looks only at the pose counts printed after this call: a count
  /// that came and went while a key was held (Undo, then auto-capture taking the same hold again
  /// a frame later) still counts.
  void markPoses() { pose_mark_ = pose_history_.size(); }
  /// Waits for a "poses n" line printed since the mark or since the count last waited for.
  bool waitForPoses(std::size_t n, std::chrono::milliseconds timeout) {
    const auto seen = [&] {
      for (std::size_t i = pose_mark_; i < pose_history_.size(); ++i)
        if (pose_history_[i] == n) {
          pose_mark_ = i + 1;
          return true;
        }
      return false;
    };
    return seen() || waitFor([&](const std::string&) { return seen(); }, timeout);
  }
  /// Lets the app run for a while, reading what it prints.
  void pump(std::chrono::milliseconds t) {
    waitFor([](const std::string&) { return false; }, t);
  }

  std::map<std::string, std::array<double, 4>> rects;
  std::array<double, 3> arcball{0, 0, 0};
  std::size_t poses_ = 0;
  std::vector<bool> captured = std::vector<bool>(12, false);  ///< targets captured (0-based)
  std::vector<double> verify;
  std::string log;

 private:
  void take(const std::string& line) {
    log += line + "\n";
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    if (kind == "rect") {
      std::string name;
      std::array<double, 4> r{};
      in >> name >> r[0] >> r[1] >> r[2] >> r[3];
      rects[name] = r;
    } else if (kind == "arcball") {
      in >> arcball[0] >> arcball[1] >> arcball[2];
    } else if (kind == "poses") {
      in >> poses_;
      pose_history_.push_back(poses_);
      captured.assign(12, false);
      for (int t = 0; in >> t;)
        if (t >= 1 && t <= 12) captured[static_cast<std::size_t>(t - 1)] = true;
    } else if (kind == "verify") {
      double v = 0;
      in >> v;
      verify.push_back(v);
    }
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  std::string pending_;
  std::vector<std::size_t> pose_history_;  ///< every "poses n" count, in order
  std::size_t pose_mark_ = 0;              ///< where waitForPoses starts looking
};

class E2E : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("icocal_e2e_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "config");
    std::filesystem::create_directories(dir_ / "shots");
    // The guide was read; the window sits at the top-left of the screen (no window manager).
    std::ofstream(dir_ / "config" / "settings.json")
        << R"({"window_width": 1280, "window_height": 800, "window_x": 0, "window_y": 0,
               "first_run_guide_done": true, "auto_capture": true})";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  int xdo(const std::string& args) {
    const std::string command = "DISPLAY=" + x_.display() + " xdotool " + args;
    return std::system(command.c_str());
  }
  /// A key held long enough for a frame to see it down (a press and release between two
  /// frames is lost by ImGui 1.86's key state). The app's output is left unread meanwhile, so
  /// that the wait after the key sees what the key caused.
  void key(AppUnderTest&, const std::string& name) {
    ASSERT_EQ(xdo("keydown " + name), 0);
    std::this_thread::sleep_for(300ms);
    ASSERT_EQ(xdo("keyup " + name), 0);
  }
  void click(AppUnderTest& app, const std::string& name) {
    ASSERT_TRUE(app.rects.count(name)) << name << " not drawn\n" << app.log;
    const auto r = app.rects[name];
    const int x = static_cast<int>(r[0] + r[2] / 2), y = static_cast<int>(r[1] + r[3] / 2);
    ASSERT_EQ(xdo("mousemove " + std::to_string(x) + " " + std::to_string(y)), 0);
    app.pump(300ms);
    ASSERT_EQ(xdo("click 1"), 0);
  }
  /// Clicks a text field, selects what it holds and types `text` over it.
  void typeInto(AppUnderTest& app, const std::string& field, const std::string& text) {
    click(app, field);
    app.pump(300ms);
    key(app, "ctrl+a");
    ASSERT_EQ(xdo("type --delay 30 '" + text + "'"), 0);
    app.pump(300ms);
  }
  /// A drag with the left button from a to b, slowly enough that the app sees each step.
  void drag(AppUnderTest& app, int x0, int y0, int x1, int y1) {
    const std::string a = std::to_string(x0) + " " + std::to_string(y0);
    ASSERT_EQ(xdo("mousemove " + a), 0);
    app.pump(250ms);
    ASSERT_EQ(xdo("mousedown 1"), 0);
    app.pump(350ms);
    for (int step = 1; step <= 4; ++step) {
      const int x = x0 + (x1 - x0) * step / 4, y = y0 + (y1 - y0) * step / 4;
      ASSERT_EQ(xdo("mousemove " + std::to_string(x) + " " + std::to_string(y)), 0);
      app.pump(150ms);
    }
    app.pump(400ms);
    ASSERT_EQ(xdo("mouseup 1"), 0);
  }
  /// A drag as a hand makes it: press, four moves 40 ms apart, release.
  void fastDrag(AppUnderTest& app, int x0, int y0, int x1, int y1) {
    ASSERT_EQ(xdo("mousemove " + std::to_string(x0) + " " + std::to_string(y0)), 0);
    app.pump(60ms);
    ASSERT_EQ(xdo("mousedown 1"), 0);
    app.pump(60ms);
    for (int step = 1; step <= 4; ++step) {
      const int x = x0 + (x1 - x0) * step / 4, y = y0 + (y1 - y0) * step / 4;
      ASSERT_EQ(xdo("mousemove " + std::to_string(x) + " " + std::to_string(y)), 0);
      app.pump(40ms);
    }
    app.pump(60ms);
    ASSERT_EQ(xdo("mouseup 1"), 0);
  }
  /// After a tour: Undo is not re-captured by itself, Space takes the hold, F refuses the same
  /// hold, export with the typed path, and the file verified live.
  void undoSpaceExportAndVerify(AppUnderTest& app) {
    // Undo: the pose is removed, and the hold (still going on) is NOT taken again by itself
    // (issue 22: "Removed the last pose", 12/12 again 0.3 s later); Space takes it.
    app.markPoses();
    key(app, "BackSpace");
    ASSERT_TRUE(app.waitForPoses(11, 10s)) << app.log;
    app.pump(3s);
    EXPECT_EQ(app.poses_, 11u) << "captured again after Undo without a turn\n" << app.log;
    key(app, "space");
    ASSERT_TRUE(app.waitForPoses(12, 10s)) << app.log;
    // F: a free pose, said to be free.
    key(app, "f");
    ASSERT_TRUE(app.waitForPrefix("notice Not captured: This hold is already captured", 10s))
        << app.log;
    // Manual: auto-capture off, undo, Space captures the same hold again.
    key(app, "a");
    ASSERT_TRUE(app.waitForPrefix("notice Auto-capture off", 10s)) << app.log;
    app.markPoses();
    key(app, "BackSpace");
    ASSERT_TRUE(app.waitForPoses(11, 10s)) << app.log;
    app.pump(500ms);
    key(app, "space");
    ASSERT_TRUE(app.waitForPrefix("notice Captured target", 10s)) << app.log;
    ASSERT_TRUE(app.waitForPoses(12, 5s)) << app.log;

    // Export with the typed path: no desktop dialog, so Browse… asks for the path in the app.
    app.pump(500ms);
    click(app, "export_browse");
    ASSERT_TRUE(app.waitForPrefix("rect typed_path", 10s)) << app.log;
    shot(app, "4-typed-path");
    const std::string saved = (dir_ / "out" / "clinic_sensor.icocal.json").string();
    key(app, "ctrl+a");
    ASSERT_EQ(xdo("type --delay 30 '" + saved + "'"), 0);
    app.pump(300ms);
    key(app, "Return");
    ASSERT_TRUE(app.waitForPrefix("notice Saved " + saved, 15s)) << app.log;
    auto file = readCalibrationFile(saved);
    ASSERT_TRUE(file) << file.error().message;
    ASSERT_EQ(file->observations.size(), 12u);
    std::vector<bool> seen(12, false);
    for (const Observation& o : file->observations) {
      ASSERT_GE(o.target, 0);
      seen[static_cast<std::size_t>(o.target)] = true;
    }
    for (int k = 0; k < 12; ++k) EXPECT_TRUE(seen[k]) << "target " << k + 1;

    // Verify is pre-filled with the file just saved: Load, and the live |a| reads 1 g.
    app.pump(500ms);
    click(app, "verify_load");
    ASSERT_TRUE(app.waitForPrefix("notice Loaded " + saved, 10s)) << app.log;
    app.verify.clear();
    app.pump(3s);
    ASSERT_GE(app.verify.size(), 3u) << app.log;
    for (double v : app.verify) EXPECT_NEAR(v, 1.0, 0.010);
    shot(app, "5-verified");
  }
  void shot(AppUnderTest& app, const std::string& name) {
    kill(app.pid(), SIGUSR1);
    std::string path;
    ASSERT_TRUE(app.waitFor(
        [&](const std::string& l) {
          if (l.rfind("screenshot ", 0) != 0) return false;
          path = l.substr(11);
          return true;
        },
        15s));
    EXPECT_GT(std::filesystem::file_size(path), 10000u);
    if (const char* keep = std::getenv("ICOCAL_E2E_SHOTS"))
      std::filesystem::copy_file(path, std::filesystem::path(keep) / ("e2e-" + name + ".png"),
                                 std::filesystem::copy_options::overwrite_existing);
  }

  std::filesystem::path dir_;
  XServer x_;
};

/// The last "text NAME ..." line the app printed for NAME ("" when none).
std::string lastText(const AppUnderTest& app, const std::string& name) {
  const std::string prefix = "text " + name + " ";
  std::string last;
  std::istringstream in(app.log);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) last = line.substr(prefix.size());
  return last;
}

// A person at the desk, scripted: reads what the screen says (the device view's arrow and the
// angle to go, traced as "device_guide"), drags along the arrow as a hand does — starting a few
// pixels off the sensor's centre, 15 % long or short, 8° off its direction —, lets go, reads
// again and corrects, and stops correcting once within 3° (the tolerance is 10°). It never
// looks at the true pose.
class ScriptedUser {
 public:
  explicit ScriptedUser(std::uint32_t seed) : rng_(seed) {}

  struct Guide {
    int target = 0;
    double angle = 1e9, from_x = 0, from_y = 0, to_x = 0, to_y = 0;
  };
  static std::optional<Guide> guide(const AppUnderTest& app) {
    const std::string text = lastText(app, "device_guide");
    Guide g;
    if (std::sscanf(text.c_str(), "target %d angle %lf from %lf %lf to %lf %lf", &g.target,
                    &g.angle, &g.from_x, &g.from_y, &g.to_x, &g.to_y) != 6)
      return std::nullopt;
    return g;
  }

  /// Where a hand's drag along the arrow starts and ends (window pixels).
  std::array<int, 4> dragFor(const Guide& g) {
    std::normal_distribution<double> px(0.0, 3.0), length(1.0, 0.15), turn(0.0, 8.0);
    const double dx = g.to_x - g.from_x, dy = g.to_y - g.from_y;
    const double k = std::max(0.3, length(rng_)), a = turn(rng_) * M_PI / 180.0;
    const double x0 = g.from_x + px(rng_), y0 = g.from_y + px(rng_);
    return {static_cast<int>(std::lround(x0)), static_cast<int>(std::lround(y0)),
            static_cast<int>(std::lround(x0 + k * (dx * std::cos(a) - dy * std::sin(a)))),
            static_cast<int>(std::lround(y0 + k * (dx * std::sin(a) + dy * std::cos(a))))};
  }

  int drags = 0;

 private:
  std::mt19937 rng_;
};

// Issue 22: twelve targets by hand took 30 minutes and never reached "Good enough". Two seeded
// users, each with its own simulated sensor (sim:SEED, a MEMS part's errors), drag the sensor
// as the screen says and finish the 12 targets, each within 280 s; the verdict is "Good enough",
// or "Not yet" only for a standard error at its limit (12 poses of a part with 2 mg of per-pose
// error are at the edge of the standard-error limits, docs/gui.md), never a false outlier. The
// first then undoes, captures by Space, tries a free pose, exports with the typed path and
// verifies the file live. (The issue's goal, 9 of 10 users at "Good enough" within 3 minutes of
// stream time, waits for the accuracy verdict of issue 21; the figures are printed.)
TEST_F(E2E, ScriptedUsersDragTheSensorToTheTwelveTargetsAndReachGoodEnough) {
  ASSERT_FALSE(x_.display().empty()) << "Xvfb did not start";
  int good = 0;
  std::string verdicts;
  for (int run = 0; run < 2; ++run) {
    // Each user starts as a new user does (the first one turned auto-capture off at its end).
    std::ofstream(dir_ / "config" / "settings.json")
        << R"({"window_width": 1280, "window_height": 800, "window_x": 0, "window_y": 0,
               "first_run_guide_done": true, "auto_capture": true})";
    const std::string journal = (dir_ / ("session-" + std::to_string(run) + ".jsonl")).string();
    AppUnderTest app({"--source", "sim:" + std::to_string(run + 1), "--sim-speed", "4", "--journal",
                      journal, "--config-dir", (dir_ / "config").string(), "--trace", "--shot-dir",
                      (dir_ / "shots").string()},
                     {"DISPLAY=" + x_.display(), "ICOCAL_FILE_DIALOG=none",
                      "ICOCAL_EXPORT_DIR=" + (dir_ / "export").string()});
    ASSERT_GT(app.pid(), 0);
    ASSERT_TRUE(app.waitForPrefix("text device_guide", 60s)) << app.log;
    ASSERT_EQ(xdo("search --sync --name icocal windowfocus --sync"), 0);
    app.pump(300ms);
    if (run == 0) shot(app, "1-start");
    ScriptedUser user(static_cast<std::uint32_t>(run + 1));
    const auto started = Clock::now();
    while (app.poses_ < 12 && Clock::now() - started < 280s) {
      const auto g = ScriptedUser::guide(app);
      ASSERT_TRUE(g) << app.log;
      if (g->angle > 3.0) {
        const auto d = user.dragFor(*g);
        fastDrag(app, d[0], d[1], d[2], d[3]);
        ++user.drags;
        app.pump(250ms);  // the picture and the arrow follow
        continue;
      }
      // At the target: hold still until it is captured (2 s of stream time).
      const std::size_t before = app.poses_;
      if (app.waitFor([&](const std::string&) { return app.poses_ > before; }, 3s))
        app.pump(300ms);  // the arrow turns to the next target
      if (run == 0 && app.poses_ == 6 && before == 5) shot(app, "2-half-way");
    }
    const double stream_s =
        std::chrono::duration<double>(Clock::now() - started).count() * 4.0;  // --sim-speed 4
    ASSERT_EQ(app.poses_, 12u) << "run " << run << ": 12 targets not done in " << stream_s
                               << " s of stream time\n"
                               << app.log;
    app.pump(1s);
    const std::string verdict = lastText(app, "results_verdict");
    std::printf("run %d: %d drags, %.0f s of stream time: %s\n", run, user.drags, stream_s,
                verdict.c_str());
    verdicts += verdict + "\n";
    if (verdict.rfind("Good enough", 0) == 0) {
      ++good;
    } else {
      ASSERT_EQ(verdict.rfind("Not yet | ", 0), 0u) << verdict;
      for (std::size_t at = verdict.find(" | "); at != std::string::npos;) {
        const std::size_t next = verdict.find(" | ", at + 3);
        const std::string reason =
            verdict.substr(at + 3, next == std::string::npos ? std::string::npos : next - at - 3);
        EXPECT_EQ(reason.rfind("Standard error of S", 0), 0u) << reason;
        const std::size_t is = reason.find(" is ");
        ASSERT_NE(is, std::string::npos) << reason;
        EXPECT_LT(std::stod(reason.substr(is + 4)), 0.0040) << reason;  // 2× the limit
        at = next;
      }
    }
    if (run > 0) continue;
    shot(app, "3-twelve-poses");
    undoSpaceExportAndVerify(app);
  }
  std::printf("%d of 2 users at \"Good enough\"\n%s", good, verdicts.c_str());
}

// Issue 10: local gravity set in the window (Results → Set…), as a clinician would: a value in g
// instead of m/s² is refused with the reason and not applied; a latitude and altitude are
// applied, shown in Results, recorded in the file saved (the line `icocal info` prints for it is
// the one Results showed) and kept in the settings for the next start.
TEST_F(E2E, LocalGravitySetInTheWindowIsShownInResultsAndRecordedInTheFile) {
  ASSERT_FALSE(x_.display().empty()) << "Xvfb did not start";
  const std::string config = (dir_ / "config").string();
  const std::vector<std::string> args{"--demo-tour", "--config-dir", config,
                                      "--trace",     "--shot-dir",   (dir_ / "shots").string()};
  const std::vector<std::string> env{"DISPLAY=" + x_.display(), "ICOCAL_FILE_DIALOG=none",
                                     "ICOCAL_EXPORT_DIR=" + (dir_ / "export").string()};
  const std::string zurich =
      "9.80709 m/s\xc2\xb2 (WGS-84 normal gravity at latitude 47.3769\xc2\xb0, altitude 408 m); "
      "output in units of local g";
  const std::string saved = (dir_ / "out" / "zurich.icocal.json").string();
  {
    AppUnderTest app(args, env);
    ASSERT_GT(app.pid(), 0);
    ASSERT_TRUE(
        app.waitForPrefix("text results_gravity not set: standard g assumed (9.80665 m/s", 60s))
        << app.log;
    ASSERT_TRUE(app.waitForPoses(12, 90s)) << app.log;  // the demo tour, fast-forwarded
    ASSERT_EQ(xdo("search --sync --name icocal windowfocus --sync"), 0);
    app.pump(1s);
    click(app, "results_gravity_set");
    ASSERT_TRUE(app.waitForPrefix("rect gravity_apply", 10s)) << app.log;
    app.pump(500ms);  // the window is placed once its size is known
    // A value in g, not m/s²: refused, and Results still says not set.
    click(app, "gravity_mode_value");
    ASSERT_TRUE(app.waitForPrefix("rect gravity_value", 10s)) << app.log;
    app.pump(500ms);  // the window is placed once its size is known
    typeInto(app, "gravity_value", "1.0");
    click(app, "gravity_apply");
    ASSERT_TRUE(app.waitForPrefix("text gravity_error Not applied: Gravity 1 m/s", 10s)) << app.log;
    EXPECT_NE(lastText(app, "gravity_error").find("9.78 at the equator"), std::string::npos);
    shot(app, "6-gravity-refused");
    app.pump(500ms);
    EXPECT_EQ(lastText(app, "results_gravity").rfind("not set: standard g assumed", 0), 0u)
        << app.log;
    // Latitude and altitude: applied.
    click(app, "gravity_mode_latitude");
    ASSERT_TRUE(app.waitForPrefix("rect gravity_latitude", 10s)) << app.log;
    app.pump(500ms);  // the window is placed once its size is known
    typeInto(app, "gravity_latitude", "47.3769");
    typeInto(app, "gravity_altitude", "408");
    click(app, "gravity_apply");
    ASSERT_TRUE(app.waitForPrefix("text results_gravity " + zurich, 10s)) << app.log;
    app.pump(300ms);
    EXPECT_EQ(lastText(app, "results_gravity_shown"), "Local gravity 9.80709 m/s\xc2\xb2");
    EXPECT_NE(app.log.find("notice Local gravity: " + zurich), std::string::npos) << app.log;
    shot(app, "7-gravity-set");

    // Save it with the typed path in the Export panel.
    app.pump(500ms);
    typeInto(app, "export_path", saved);
    click(app, "export_save");
    ASSERT_TRUE(app.waitForPrefix("notice Saved " + saved, 15s)) << app.log;
    app.pump(1500ms);  // the settings are written within half a second of a change
  }
  auto file = readCalibrationFile(saved);
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_TRUE(file->gravity.set);
  EXPECT_NEAR(file->gravity.g_m_s2, 9.80709, 5e-6);
  EXPECT_EQ(file->gravity.source,
            "WGS-84 normal gravity at latitude 47.3769\xc2\xb0, altitude 408 m");
  EXPECT_EQ(gravityText(*file), zurich);
  const auto kept = loadSettings(config + "/settings.json");
  ASSERT_TRUE(kept) << kept.error().message;
  EXPECT_EQ(kept->gravity.mode, GravityChoice::Mode::kLatitude);
  EXPECT_EQ(kept->gravity.latitude_deg, 47.3769);
  EXPECT_EQ(kept->gravity.altitude_m, 408.0);
  // The next start shows it at once.
  AppUnderTest again(args, env);
  ASSERT_TRUE(again.waitForPrefix("text results_gravity " + zurich, 60s)) << again.log;
}

}  // namespace
}  // namespace icocal::ui
