// `cmake --install` into a fresh prefix: the programs, the profiles, the udev rules, and the
// installed `icocal` reading its profiles from <prefix>/share/icocal/profiles.
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/cli_test.hpp"

namespace icocal {
namespace {

namespace fs = std::filesystem;

class InstallTest : public test_support::CliTest {
 protected:
  std::size_t profilesInSources() const {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(ICOCAL_SOURCE_DIR "/assets/profiles"))
      n += e.path().extension() == ".json" ? 1 : 0;
    return n;
  }
};

TEST_F(InstallTest, AnInstalledIcocalFindsItsOwnProfiles) {
  const std::string prefix = path("prefix");
  const auto installed =
      sh(std::string(ICOCAL_CMAKE) + " --install " ICOCAL_BINARY_DIR " --prefix " + prefix);
  ASSERT_EQ(installed.status, 0) << installed.err;
  EXPECT_TRUE(fs::is_regular_file(prefix + "/bin/icocal"));
  EXPECT_TRUE(fs::is_regular_file(prefix + "/share/icocal/udev/70-icocal.rules"));
  const std::string profiles = prefix + "/share/icocal/profiles";
  std::size_t copied = 0;
  for (const auto& e : fs::directory_iterator(profiles)) copied += e.path().extension() == ".json";
  EXPECT_EQ(copied, profilesInSources());
  EXPECT_GE(copied, 3u);

#ifdef ICOCAL_WITH_DEVICES
  const std::string devices = "env -u ICOCAL_PROFILE_DIR " + prefix + "/bin/icocal devices";
  std::string loaded = " (";  // appended, not prefixed: GCC 12 warns wrongly on "(" + string
  loaded += std::to_string(copied);
  loaded += " loaded)";
  auto r = sh(devices);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("device profiles: " + profiles + loaded), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "");
  // A broken profile in that folder is named, and the others still load.
  std::ofstream(profiles + "/broken.json") << "{ \"name\": ";
  r = sh(devices);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(loaded), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("broken.json"), std::string::npos) << r.err;
  // The build tree's icocal reads the profiles in the sources.
  r = sh("env -u ICOCAL_PROFILE_DIR " ICOCAL_CLI " devices");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("device profiles: " ICOCAL_SOURCE_DIR "/assets/profiles"), std::string::npos)
      << r.out;
#endif
}

}  // namespace
}  // namespace icocal
