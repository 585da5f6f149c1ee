// An Xvfb server of the test's own, and the process spawning the GUI tests share.
//
// The tests start Xvfb themselves rather than through xvfb-run: xvfb-run's exit status is its
// own when its clean-up fails (5, seen in CI while other servers came and went), which hides
// the app's; and `-displayfd` lets the server pick a free display without the race of lock
// files read by concurrent scripts.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace icocal::ui::testing {

/// Starts argv[0] (searched in PATH) with the test's environment plus `extra_env`; its stdout,
/// and its stderr when `merge_stderr`, go to `stdout_fd` (the test's own when negative).
/// Returns the child's pid, or -1.
pid_t spawnProcess(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env,
                   int stdout_fd, bool merge_stderr = false);

/// Waits for the child and returns its exit status, or -1 when a signal ended it.
int waitForExit(pid_t pid);

/// An Xvfb server on a free display, stopped when this goes out of scope.
class XServer {
 public:
  /// `screen` is WIDTHxHEIGHTxDEPTH, e.g. "1280x800x24".
  explicit XServer(const std::string& screen = "1280x800x24");
  ~XServer();
  XServer(const XServer&) = delete;
  XServer& operator=(const XServer&) = delete;

  /// ":N", or empty when the server did not start within 20 s.
  const std::string& display() const { return display_; }

 private:
  pid_t pid_ = -1;
  std::string display_;
};

/// What a program printed (stdout and stderr) and its exit status (-1 after a signal).
struct RunResult {
  int status = -1;
  std::string output;
};

/// The environment icocal-app needs in this build: in the sanitizer build, Mesa's driver is
/// preloaded so that it stays mapped until the leak check at exit (when GLFW unloads it, the
/// blocks its globals pointed to look leaked).
std::vector<std::string> appEnvironment();

/// Runs argv to its end on its own X server of the given screen size.
RunResult runOnOwnServer(const std::vector<std::string>& argv, const std::string& screen,
                         const std::vector<std::string>& extra_env = {});

}  // namespace icocal::ui::testing
