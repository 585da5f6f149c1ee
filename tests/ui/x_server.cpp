#include "tests/ui/x_server.hpp"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>

extern char** environ;

namespace icocal::ui::testing {

pid_t spawnProcess(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env,
                   int stdout_fd, bool merge_stderr) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
  for (const std::string& e : extra_env) env_strings.push_back(e);
  std::vector<char*> env, args;
  for (std::string& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdout_fd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDOUT_FILENO);
    if (merge_stderr) posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDERR_FILENO);
  }
  pid_t pid = -1;
  if (posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), env.data()) != 0)
    pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int waitForExit(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

XServer::XServer(const std::string& screen) {
  using Clock = std::chrono::steady_clock;
  int fds[2];
  if (pipe(fds) != 0) return;
  pid_ = spawnProcess(
      {"Xvfb", "-displayfd", std::to_string(fds[1]), "-screen", "0", screen, "-nolisten", "tcp"},
      {}, -1);
  close(fds[1]);
  // Xvfb writes the display number and a newline once it accepts connections.
  std::string number;
  const auto end = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < end && number.find('\n') == std::string::npos) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 1000) <= 0) continue;
    char buffer[32] = {};
    const ssize_t n = read(fds[0], buffer, sizeof buffer - 1);
    if (n <= 0) break;
    number.append(buffer, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  while (!number.empty() && (number.back() == '\n' || number.back() == ' ')) number.pop_back();
  if (!number.empty() && number.find_first_not_of("0123456789") == std::string::npos)
    display_ = ":" + number;
}

XServer::~XServer() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    waitForExit(pid_);
  }
}

std::vector<std::string> appEnvironment() {
#ifdef ICOCAL_GL_DRIVER_PRELOAD
  return {"LD_PRELOAD=" ICOCAL_GL_DRIVER_PRELOAD};
#else
  return {};
#endif
}

RunResult runOnOwnServer(const std::vector<std::string>& argv, const std::string& screen,
                         const std::vector<std::string>& extra_env) {
  RunResult r;
  const XServer x(screen);
  if (x.display().empty()) {
    r.output = "Xvfb did not start";
    return r;
  }
  int fds[2];
  if (pipe(fds) != 0) return r;
  std::vector<std::string> env = extra_env;
  env.push_back("DISPLAY=" + x.display());
  const pid_t pid = spawnProcess(argv, env, fds[1], /*merge_stderr=*/true);
  close(fds[1]);
  if (pid < 0) {
    close(fds[0]);
    r.output = "cannot start " + argv[0];
    return r;
  }
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(fds[0], buffer, sizeof buffer);
    if (n > 0) {
      r.output.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  close(fds[0]);
  r.status = waitForExit(pid);
  return r;
}

}  // namespace icocal::ui::testing
