// A fixture for tests that run the `icocal` CLI as a process on real files in a fresh temporary
// folder. The test target defines ICOCAL_CLI as the path of the icocal executable.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace icocal::test_support {

/// Exit status and captured output of a process.
struct ProcessResult {
  int status = -1;
  std::string out, err;
};

/// The whole contents of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Each test gets its own folder, removed afterwards.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("icocal-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  /// A path inside the test's folder.
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  /// Runs a shell command line, capturing stdout and stderr.
  ProcessResult sh(const std::string& command) {
    const std::filesystem::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = command + " >" + out.string() + " 2>" + err.string();
    ProcessResult r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  /// Runs `icocal ARGS`.
  ProcessResult icocal(const std::string& args) { return sh(std::string(ICOCAL_CLI) + " " + args); }

  std::filesystem::path dir_;
};

}  // namespace icocal::test_support
