// Device profiles: the shipped ones load, and bad files are refused naming the field.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include "core/capture/session.hpp"
#include "device/profile.hpp"
#include "device/source.hpp"

namespace icocal {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const std::string kProfiles = ICOCAL_PROFILE_DIR_FOR_TESTS;

TEST(Profiles, ShippedProfilesLoadAndMatch) {
  ProfileSet set = loadProfiles(kProfiles);
  for (const Error& e : set.problems) ADD_FAILURE() << e.message;
  ASSERT_GE(set.profiles.size(), 3u);
  const DeviceProfile* hid = set.find(Transport::Hid, 0x1209, 0xa345);
  ASSERT_NE(hid, nullptr);
  EXPECT_EQ(hid->name, "icocal-mu-imu-hid");
  EXPECT_EQ(hid->report.report_id, 1);
  EXPECT_EQ(hid->report.length, 64);
  EXPECT_EQ(hid->report.max_frames, 9);
  EXPECT_EQ(hid->report.axes[2].offset, 4);
  EXPECT_TRUE(hid->report.temperature.present());
  EXPECT_EQ(hid->report.temperature_invalid, -32768);
  EXPECT_EQ(hid->sensitivity, 256.0);
  ASSERT_EQ(hid->start.size(), 1u);
  EXPECT_EQ(hid->start[0].kind, DeviceCommand::Kind::HidOutput);
  EXPECT_EQ(hid->start[0].bytes, (std::vector<std::uint8_t>{2, 1, 0x64, 0, 0, 0, 0, 0}));
  const DeviceProfile* usb = set.find(Transport::Usb, 0x1209, 0xa346);
  ASSERT_NE(usb, nullptr);
  EXPECT_EQ(usb->in_endpoint, 0x81);
  ASSERT_EQ(usb->start.size(), 1u);
  EXPECT_EQ(usb->start[0].kind, DeviceCommand::Kind::UsbControl);
  EXPECT_EQ(usb->start[0].request, 1);
  EXPECT_EQ(usb->start[0].value, 100);
  // Serial: a wildcard profile matches any port.
  const DeviceProfile* serial = set.find(Transport::Serial, 0x2341, 0x0043);
  ASSERT_NE(serial, nullptr);
  EXPECT_EQ(serial->sensitivity, 8192.0);
  EXPECT_EQ(set.find(Transport::Hid, 0x1209, 0x0001), nullptr);
  EXPECT_NE(set.byName("icocal-mu-imu-usb"), nullptr);
}

// Each case: a change to the reference HID profile and the field the error must name.
struct BadCase {
  const char* what;
  std::function<void(nlohmann::json&)> change;
  const char* field;
};

TEST(Profiles, BadProfilesAreRefusedNamingTheField) {
  const nlohmann::json good =
      nlohmann::json::parse(readFile(kProfiles + "/icocal-mu-imu-hid.json"));
  ASSERT_TRUE(parseProfile(good.dump(), "good.json").ok());
  const std::vector<BadCase> cases = {
      {"no name", [](auto& j) { j.erase("name"); }, "`name` is missing"},
      {"bad transport", [](auto& j) { j["transport"] = "bluetooth"; }, "`transport`"},
      {"no vid", [](auto& j) { j.erase("vid"); }, "`vid` is missing"},
      {"vid too big", [](auto& j) { j["vid"] = 70000; }, "`vid` must be in 0..65535"},
      {"vid not hex", [](auto& j) { j["vid"] = "12g9"; }, "`vid`"},
      {"no report", [](auto& j) { j.erase("report"); }, "`report` is missing"},
      {"axis past end", [](auto& j) { j["report"]["axes"][1]["offset"] = 5; }, "`report.axes[1]`"},
      {"two axes", [](auto& j) { j["report"]["axes"].erase(2); },
       "`report.axes` must be an array of 3"},
      {"bad type", [](auto& j) { j["report"]["axes"][0]["type"] = "float"; },
       "`report.axes[0].type`"},
      {"bad endian", [](auto& j) { j["report"]["axes"][0]["endian"] = "middle"; },
       "`report.axes[0].endian`"},
      {"frames overflow", [](auto& j) { j["report"]["frames"]["max"] = 10; }, "`report.frames`"},
      {"signed sequence", [](auto& j) { j["report"]["sequence"]["type"] = "int16"; },
       "`report.sequence.type`"},
      {"order not permutation",
       [](auto& j) {
         j["report"]["axis_order"] = {0, 0, 2};
       },
       "`report.axis_order`"},
      {"sign 2",
       [](auto& j) {
         j["report"]["axis_sign"] = {1, 2, 1};
       },
       "`report.axis_sign[1]`"},
      {"no sensitivity", [](auto& j) { j.erase("sensitivity_per_g"); },
       "`sensitivity_per_g` is missing"},
      {"zero sensitivity", [](auto& j) { j["sensitivity_per_g"] = 0; },
       "`sensitivity_per_g` must be greater than 0"},
      {"string rate", [](auto& j) { j["rate_hz"] = "fast"; }, "`rate_hz` must be a number"},
      {"zero of 2",
       [](auto& j) {
         j["zero"] = {0, 0};
       },
       "`zero` must be 3 numbers"},
      {"bad command type", [](auto& j) { j["start"][0]["type"] = "telepathy"; }, "`start[0].type`"},
      {"usb command on hid", [](auto& j) { j["stop"][0]["type"] = "usb_control"; },
       "`stop[0].type`"},
      {"bad hex", [](auto& j) { j["start"][0]["data"] = "02 0z"; }, "`start[0].data`"},
      {"odd hex", [](auto& j) { j["start"][0]["data"] = "021"; }, "`start[0].data`"},
      {"report length 0", [](auto& j) { j["report"]["length"] = 0; }, "`report.length`"},
      {"pose error 60 mg", [](auto& j) { j["pose_error_mg"] = 60; }, "`pose_error_mg` must be"},
      {"negative pose error", [](auto& j) { j["pose_error_mg"] = -1; }, "`pose_error_mg`"},
      {"pose error text", [](auto& j) { j["pose_error_mg"] = "2 mg"; }, "`pose_error_mg`"},
  };
  for (const BadCase& c : cases) {
    nlohmann::json j = good;
    c.change(j);
    auto p = parseProfile(j.dump(), "bad.json");
    ASSERT_FALSE(p.ok()) << c.what;
    EXPECT_NE(p.error().message.find("'bad.json'"), std::string::npos) << p.error().message;
    EXPECT_NE(p.error().message.find(c.field), std::string::npos)
        << c.what << ": " << p.error().message;
  }
}

// The per-pose model error: 2 mg unless the profile says, and it reaches the identity the
// session and its verdict use.
TEST(Profiles, PoseErrorDefaultsToTwoMgAndTravelsToTheSessionIdentity) {
  nlohmann::json j = nlohmann::json::parse(readFile(kProfiles + "/icocal-mu-imu-hid.json"));
  j.erase("pose_error_mg");
  auto p = parseProfile(j.dump(), "default.json");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_DOUBLE_EQ(p->pose_error_g, 0.002);
  j["pose_error_mg"] = 3.5;
  p = parseProfile(j.dump(), "worse.json");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_DOUBLE_EQ(p->pose_error_g, 0.0035);
  DeviceInfo info;
  EXPECT_TRUE(std::isnan(info.pose_error_g));  // no profile: unknown, the session's default
  p->describe(info);
  EXPECT_DOUBLE_EQ(info.pose_error_g, 0.0035);
  const SensorIdentity id = info.identity();
  EXPECT_DOUBLE_EQ(id.pose_error_g, 0.0035);
  Session session(id);
  EXPECT_DOUBLE_EQ(session.options().fit.pose_model_error_g, 0.0035);
  // The journal keeps it: a reopened session judges with the same figure.
  const std::filesystem::path journal =
      std::filesystem::temp_directory_path() / ("icocal-pose-error-" + std::to_string(::getpid()));
  std::filesystem::remove(journal);
  ASSERT_TRUE(session.startJournal(journal.string()).ok());
  auto reopened = Session::reopen(journal.string());
  std::filesystem::remove(journal);
  ASSERT_TRUE(reopened.ok()) << reopened.error().message;
  EXPECT_DOUBLE_EQ(reopened->options().fit.pose_model_error_g, 0.0035);
  EXPECT_DOUBLE_EQ(reopened->device().pose_error_g, 0.0035);
  EXPECT_DOUBLE_EQ(Session(SensorIdentity{}).options().fit.pose_model_error_g, 0.002);
}

TEST(Profiles, NotJsonAndMissingFilesAreClearErrors) {
  auto p = parseProfile("{ \"name\": ", "cut.json");
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("'cut.json' is not valid JSON"), std::string::npos);
  // A number beyond double (found by the fuzzer: nlohmann throws out_of_range, not parse_error).
  auto huge = parseProfile("4e444", "huge.json");
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.error().message.find("'huge.json' is not valid JSON"), std::string::npos);
  auto huge_field = parseProfile("{\"name\": \"x\", \"rate_hz\": 1e999}", "huge2.json");
  ASSERT_FALSE(huge_field.ok());
  auto a = parseProfile("[1, 2]", "array.json");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("must be an object"), std::string::npos);
  auto m = loadProfile("/nonexistent/profile.json");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("/nonexistent/profile.json"), std::string::npos);
}

TEST(Profiles, AHugeFileIsRefusedWithoutBeingReadWhole) {
  // A valid profile followed by 2 MiB of blanks is still valid JSON: only the cap refuses it.
  const std::string path = ::testing::TempDir() + "icocal_huge_profile.json";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << readFile(kProfiles + "/icocal-mu-imu-hid.json") << std::string(2u << 20, ' ');
  }
  auto p = loadProfile(path);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("is larger than 1024 KiB"), std::string::npos)
      << p.error().message;
  std::filesystem::remove(path);
}

TEST(Profiles, DirectoryWithABadFileKeepsTheGoodOnesAndSaysWhich) {
  const auto dir = std::filesystem::temp_directory_path() / "icocal_profiles_test";
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kProfiles + "/icocal-mu-imu-hid.json", dir / "a.json",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "b.json") << "{\"name\": \"broken\", \"transport\": \"hid\"}";
  std::ofstream(dir / "c.json") << readFile(kProfiles + "/icocal-mu-imu-hid.json");  // same name
  ProfileSet set = loadProfiles(dir.string());
  EXPECT_EQ(set.profiles.size(), 1u);
  ASSERT_EQ(set.problems.size(), 2u);
  EXPECT_NE(set.problems[0].message.find("b.json"), std::string::npos);
  EXPECT_NE(set.problems[1].message.find("already used"), std::string::npos);

  SourceOptions options;
  options.profile_dir = dir.string();
  auto none = resolveProfile(options, Transport::Usb, 0x1209, 0xa346);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no device profile for usb device 1209:a346"),
            std::string::npos);
  EXPECT_NE(none.error().message.find("b.json"), std::string::npos);  // says what was skipped
  auto found = resolveProfile(options, Transport::Hid, 0x1209, 0xa345);
  EXPECT_TRUE(found.ok());
  std::filesystem::remove_all(dir);

  ProfileSet missing = loadProfiles("/nonexistent/profiles");
  ASSERT_EQ(missing.problems.size(), 1u);
  EXPECT_NE(missing.problems[0].message.find("ICOCAL_PROFILE_DIR"), std::string::npos);
}

}  // namespace
}  // namespace icocal
