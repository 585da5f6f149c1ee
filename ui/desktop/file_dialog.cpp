#include "ui/desktop/file_dialog.hpp"

#include "ui/desktop/portal_dialog.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace icocal::ui {

namespace {

bool onPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string p = path;
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = p.find(':', start);
    const std::string dir =
        p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!dir.empty() && access((dir + "/" + program).c_str(), X_OK) == 0) return true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return false;
}

/// Runs argv, returns its stdout and exit status.
Result<std::pair<std::string, int>> capture(const std::vector<std::string>& argv) {
  int fds[2];
  if (pipe(fds) != 0) return Error{"cannot run " + argv[0] + ": no pipe"};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return Error{"cannot run " + argv[0]};
  }
  std::string out;
  std::array<char, 4096> buffer{};
  for (;;) {
    const ssize_t n = read(fds[0], buffer.data(), buffer.size());
    if (n <= 0) break;
    out.append(buffer.data(), static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return std::make_pair(out, WIFEXITED(status) ? WEXITSTATUS(status) : 255);
}

}  // namespace

namespace {

/// zenity or kdialog, whichever suits the desktop, or "".
std::string dialogProgram() {
  const char* desktop = std::getenv("XDG_CURRENT_DESKTOP");
  const bool kde = desktop && std::string(desktop).find("KDE") != std::string::npos;
  if (kde && onPath("kdialog")) return "kdialog";
  if (onPath("zenity")) return "zenity";
  if (onPath("kdialog")) return "kdialog";
  return "";
}

}  // namespace

std::string desktopFileDialog() {
  if (const char* forced = std::getenv("ICOCAL_FILE_DIALOG")) {
    const std::string f = forced;
    if (f == "none" || f.empty()) return "";
    if (f == "portal") return portalAvailable() ? f : "";
    return onPath(f) ? f : "";
  }
  if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY")) return "";
  if (portalAvailable()) return "portal";
  return dialogProgram();
}

std::vector<std::string> dialogCommand(const std::string& program, const DialogRequest& r) {
  std::vector<std::string> argv{program};
  if (program == "kdialog") {
    argv.push_back(r.kind == DialogKind::kSave ? "--getsavefilename" : "--getopenfilename");
    argv.push_back(r.initial_path.empty() ? "." : r.initial_path);
    if (!r.filter_glob.empty()) argv.push_back(r.filter_name + " (" + r.filter_glob + ")");
    argv.push_back("--title");
    argv.push_back(r.title);
    return argv;
  }
  argv.push_back("--file-selection");
  argv.push_back("--title=" + r.title);
  if (r.kind == DialogKind::kSave) {
    argv.push_back("--save");
    argv.push_back("--confirm-overwrite");
  }
  if (!r.initial_path.empty()) argv.push_back("--filename=" + r.initial_path);
  if (!r.filter_glob.empty())
    argv.push_back("--file-filter=" + r.filter_name + " | " + r.filter_glob);
  argv.push_back("--file-filter=All files | *");
  return argv;
}

namespace {

/// Runs zenity or kdialog and reads its answer.
Result<std::string> runDialogProgram(const std::vector<std::string>& argv) {
  auto ran = capture(argv);
  if (!ran) return ran.error();
  auto [out, status] = *ran;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (status == 1 || out.empty()) return std::string();  // cancelled
  if (status != 0) return Error{argv[0] + " failed (exit status " + std::to_string(status) + ")"};
  return out;
}

}  // namespace

bool FileDialog::start(const DialogRequest& request) {
  if (running()) return true;
  const std::string program = desktopFileDialog();
  if (program.empty()) return false;
  if (program == "portal") {
    // A portal on the bus may still have no file chooser behind it (no backend installed):
    // then zenity or kdialog, when there is one, rather than an error.
    const std::string fallback = std::getenv("ICOCAL_FILE_DIALOG") ? "" : dialogProgram();
    answer_ = std::async(std::launch::async, [request, fallback]() -> Result<std::string> {
      auto chosen = runPortalDialog(request);
      if (chosen || fallback.empty() ||
          chosen.error().message.find("did not open") == std::string::npos)
        return chosen;
      return runDialogProgram(dialogCommand(fallback, request));
    });
    return true;
  }
  const std::vector<std::string> argv = dialogCommand(program, request);
  answer_ = std::async(std::launch::async, [argv] { return runDialogProgram(argv); });
  return true;
}

std::optional<Result<std::string>> FileDialog::poll() {
  if (!answer_.valid()) return std::nullopt;
  if (answer_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return std::nullopt;
  return answer_.get();
}

std::string defaultExportDirectory() {
  if (const char* d = std::getenv("ICOCAL_EXPORT_DIR"); d && *d) return d;
  std::string documents;
  if (onPath("xdg-user-dir")) {
    if (auto ran = capture({"xdg-user-dir", "DOCUMENTS"}); ran && ran->second == 0) {
      documents = ran->first;
      while (!documents.empty() && documents.back() == '\n') documents.pop_back();
    }
  }
  const char* home = std::getenv("HOME");
  std::error_code ec;
  // xdg-user-dir answers $HOME when no documents folder is set up: then ~/Documents if it
  // is there, else the home folder itself.
  if ((documents.empty() || (home && documents == home)) && home)
    documents = std::string(home) + "/Documents";
  if (documents.empty() || !std::filesystem::is_directory(documents, ec))
    return home ? std::string(home) + "/icocal" : std::string("icocal");
  return documents + "/icocal";
}

Status openFolder(const std::string& folder) {
  if (!onPath("xdg-open")) return Error{"cannot open the folder: xdg-open is not installed"};
  std::vector<char*> args{const_cast<char*>("xdg-open"), const_cast<char*>(folder.c_str()),
                          nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "xdg-open", &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return Error{"cannot open the folder " + folder + ": xdg-open did not start"};
  // xdg-open returns as soon as the file manager is started: reap it beside the UI.
  std::thread([pid] {
    int status = 0;
    waitpid(pid, &status, 0);
  }).detach();
  return Ok{};
}

}  // namespace icocal::ui
