// A small C++ wrapper of an in-process umockdev testbed, for tests run under umockdev-wrapper.
#pragma once

#include <umockdev.h>

#include <cstdint>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace icocal::testing {

/// Encodes bytes for an umockdev script line: below 32 as ^X, '^' as ^`, others verbatim.
inline std::string scriptBytes(std::span<const std::uint8_t> bytes) {
  std::string out;
  for (std::uint8_t b : bytes) {
    if (b < 32) {
      out += '^';
      out += static_cast<char>(b + 64);
    } else if (b == '^') {
      out += "^`";
    } else {
      out += static_cast<char>(b);
    }
  }
  return out;
}

/// Builds an umockdev script: `r DELAY DATA` (device sends) and `w 0 DATA` (client writes).
class Script {
 public:
  void read(int delay_ms, std::span<const std::uint8_t> bytes) {
    EXPECT_NE(bytes.front(), 0x20) << "umockdev eats a leading space";
    text_ += "r " + std::to_string(delay_ms) + " " + scriptBytes(bytes) + "\n";
  }
  void write(std::span<const std::uint8_t> bytes) { text_ += "w 0 " + scriptBytes(bytes) + "\n"; }
  void save(const std::string& path) const { std::ofstream(path, std::ios::binary) << text_; }

 private:
  std::string text_;
};

/// The testbed of the process (needs the umockdev preload: run under umockdev-wrapper).
class Testbed {
 public:
  Testbed() : tb_(umockdev_testbed_new()) {}
  ~Testbed() { g_object_unref(tb_); }
  Testbed(const Testbed&) = delete;
  Testbed& operator=(const Testbed&) = delete;

  bool addFromFile(const std::string& path) {
    GError* error = nullptr;
    const bool ok = umockdev_testbed_add_from_file(tb_, path.c_str(), &error);
    report(error);
    return ok;
  }
  bool addFromString(const std::string& text) {
    GError* error = nullptr;
    const bool ok = umockdev_testbed_add_from_string(tb_, text.c_str(), &error);
    report(error);
    return ok;
  }
  bool loadIoctl(const std::string& dev, const std::string& file) {
    GError* error = nullptr;
    const bool ok = umockdev_testbed_load_ioctl(tb_, dev.c_str(), file.c_str(), &error);
    report(error);
    return ok;
  }
  bool loadScript(const std::string& dev, const std::string& file) {
    GError* error = nullptr;
    const bool ok = umockdev_testbed_load_script(tb_, dev.c_str(), file.c_str(), &error);
    report(error);
    return ok;
  }
  bool attachIoctl(const std::string& dev, UMockdevIoctlBase* handler) {
    GError* error = nullptr;
    const bool ok = umockdev_testbed_attach_ioctl(tb_, dev.c_str(), handler, &error);
    report(error);
    return ok;
  }
  bool detachIoctl(const std::string& dev) {
    GError* error = nullptr;
    const bool ok = umockdev_testbed_detach_ioctl(tb_, dev.c_str(), &error);
    report(error);
    return ok;
  }
  /// Sends a uevent (ACTION "add", "remove", ...) to the udev monitors of the process.
  void uevent(const std::string& syspath, const char* action) {
    umockdev_testbed_uevent(tb_, syspath.c_str(), action);
  }
  void remove(const std::string& syspath) { umockdev_testbed_remove_device(tb_, syspath.c_str()); }
  UMockdevTestbed* get() { return tb_; }

 private:
  static void report(GError* error) {
    if (error) {
      ADD_FAILURE() << "umockdev: " << error->message;
      g_error_free(error);
    }
  }
  UMockdevTestbed* tb_;
};

/// Fails the test (with how to run it) when the umockdev preload is missing (call after a
/// Testbed exists: it sets the environment the check reads).
inline bool inMockEnvironment() {
  if (umockdev_in_mock_environment()) return true;
  ADD_FAILURE() << "run this test under umockdev-wrapper (ctest does)";
  return false;
}

}  // namespace icocal::testing
