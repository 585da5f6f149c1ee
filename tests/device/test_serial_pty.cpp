// serial: through a real pseudo-terminal (openpty) fed by the test: Raw: and plain lines,
// garbage, lines split across writes, and a hang-up in mid-stream.
#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "device/source.hpp"
#include "source_wait.hpp"

namespace icocal {
namespace {

using namespace std::chrono_literals;

class Pty {
 public:
  Pty() {
    int slave = -1;
    char name[256] = {};
    EXPECT_EQ(::openpty(&master_, &slave, name, nullptr, nullptr), 0);
    termios raw{};
    ::tcgetattr(slave, &raw);
    ::cfmakeraw(&raw);
    ::tcsetattr(slave, TCSANOW, &raw);
    slave_name_ = name;
    slave_ = slave;
  }
  ~Pty() {
    hangUp();
    if (slave_ >= 0) ::close(slave_);
  }
  void write(const std::string& text) {
    ASSERT_EQ(::write(master_, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  }
  // Closes the master side: the slave sees a hang-up. The test's own slave fd is closed
  // first so that the source's descriptor is the last one open.
  void hangUp() {
    if (slave_ >= 0) {
      ::close(slave_);
      slave_ = -1;
    }
    if (master_ >= 0) {
      ::close(master_);
      master_ = -1;
    }
  }
  void releaseSlave() {
    if (slave_ >= 0) ::close(slave_);
    slave_ = -1;
  }
  const std::string& slaveName() const { return slave_name_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_name_;
};

TEST(SerialPty, MotionCalLinesWithGarbageSplitLinesAndAHangUp) {
  Pty pty;
  SourceOptions options;
  options.profile = "motioncal-raw-serial";
  auto source = openSource("serial:" + pty.slaveName() + ":115200", options);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& serial = **source;
  EXPECT_EQ(serial.info().transport, Transport::Serial);
  EXPECT_EQ(serial.info().profile, "motioncal-raw-serial");
  EXPECT_EQ(serial.info().input.sensitivity, 8192.0);
  ASSERT_TRUE(serial.start().ok());
  pty.releaseSlave();

  pty.write("Raw:10,-20,8192,1,2,3,4,5,6\r\n");
  pty.write("Uni:0.01,-0.02,9.81,0,0,0,1,2,3\r\n");   // known, not a sample, not malformed
  pty.write("garbage !!\r\n");                        // malformed
  pty.write("Raw:1,2\r\n");                           // malformed: too few fields
  pty.write(std::string("\x01\xfe\xff\x00zz\n", 7));  // binary noise: malformed
  pty.write("Raw:30,-4");                             // split across writes
  std::this_thread::sleep_for(30ms);
  pty.write("0,8100,0,0,0,0,0,0\nRaw:40");
  std::this_thread::sleep_for(30ms);
  pty.write(",50,-8192,0,0,0,0,0,0\n");
  pty.write("Raw:40000,0,0,0,0,0,0,0,0\n");  // beyond ±4 g at 8192/g: saturated
  // The int16 ceiling, 32767/8192 = 3.99988 g < 4 g, is a clipped reading too; one count less
  // is not.
  pty.write("Raw:0,32767,0,0,0,0,0,0,0\nRaw:0,0,-32768,0,0,0,0,0,0\nRaw:32766,0,0,0,0,0,0,0,0\n");

  const auto samples = testing::readAtLeast(serial, 7);
  ASSERT_EQ(samples.size(), 7u);
  EXPECT_TRUE(samples[4].saturated());
  EXPECT_TRUE(samples[5].saturated());
  EXPECT_FALSE(samples[6].saturated());
  EXPECT_EQ(samples[0].axes, (std::array<double, 3>{10, -20, 8192}));
  EXPECT_EQ(samples[1].axes, (std::array<double, 3>{30, -40, 8100}));
  EXPECT_EQ(samples[2].axes, (std::array<double, 3>{40, 50, -8192}));
  EXPECT_FALSE(samples[2].saturated());
  EXPECT_TRUE(samples[3].saturated());
  EXPECT_LE(samples[0].t, samples[1].t);
  EXPECT_EQ(serial.counters().malformed, 3u);
  EXPECT_EQ(serial.status(), ConnectionStatus::Streaming);

  // A partial line, then the hang-up: disconnected, the partial line is not a sample.
  pty.write("Raw:99,9");
  std::this_thread::sleep_for(20ms);
  pty.hangUp();
  ASSERT_TRUE(testing::waitFor(serial, ConnectionStatus::Disconnected, 3s))
      << statusName(serial.status());
  EXPECT_NE(serial.statusMessage().find("waiting for it to come back"), std::string::npos);
  std::vector<Sample> after(8);
  EXPECT_EQ(serial.read(after), 0u);
  serial.stop();
  EXPECT_EQ(serial.counters().samples, 7u);
}

TEST(SerialPty, PlainLinesNeedAProfileThatGivesTheirUnits) {
  Pty pty;
  SourceOptions options;
  options.profile = "motioncal-raw-serial";  // the catch-all: Raw: lines at 8192 per g
  auto source = openSource("serial:" + pty.slaveName(), options);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ASSERT_TRUE((*source)->start().ok());
  pty.releaseSlave();
  pty.write("0.01,-0.02,0.998\n0.011,-0.021,0.997\nRaw:1,2,8192,0,0,0,0,0,0\n");
  const auto samples = testing::readAtLeast(**source, 1);
  ASSERT_EQ(samples.size(), 1u);  // only the Raw: line
  EXPECT_EQ(samples[0].axes[2], 8192.0);
  EXPECT_EQ((*source)->counters().malformed, 2u);
  EXPECT_EQ((*source)->status(), ConnectionStatus::Streaming);
  const std::string message = (*source)->statusMessage();
  EXPECT_NE(message.find("plain x,y,z lines"), std::string::npos) << message;
  EXPECT_NE(message.find("--profile"), std::string::npos) << message;
  (*source)->stop();
}

TEST(SerialPty, PlainTimedLinesUseTheDeviceClock) {
  Pty pty;
  // A profile for a device printing t,x,y,z[,temp] in g.
  const std::string profile =
      (std::filesystem::temp_directory_path() / ("plain-g-" + std::to_string(::getpid()) + ".json"))
          .string();
  std::ofstream(profile) << R"({"name": "plain-g", "transport": "serial", "line_format": "auto",
      "units": "g", "sensitivity_per_g": 1, "zero": [0, 0, 0], "range_g": 16, "rate_hz": 100})";
  SourceOptions options;
  options.profile = profile;
  auto source = openSource("serial:" + pty.slaveName(), options);
  std::filesystem::remove(profile);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ASSERT_TRUE((*source)->start().ok());
  pty.releaseSlave();
  pty.write("t,x,y,z\n");
  pty.write("0.010,1,2,3\n0.020 4 5 6\n0.030,7,8,oops\n");
  pty.write("0.040,7,8,9,25.5\n");
  const auto samples = testing::readAtLeast(**source, 3);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_DOUBLE_EQ(samples[0].t, 0.010);
  EXPECT_DOUBLE_EQ(samples[1].t, 0.020);
  EXPECT_EQ(samples[1].axes, (std::array<double, 3>{4, 5, 6}));
  EXPECT_DOUBLE_EQ(samples[2].t, 0.040);
  EXPECT_FLOAT_EQ(samples[2].temperature, 25.5f);
  EXPECT_EQ((*source)->counters().malformed, 1u);
  (*source)->stop();
}

TEST(SerialPty, MissingPortIsAClearError) {
  auto source = openSource("serial:/dev/ttyICOCAL_NOPE");
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.error().message.find("/dev/ttyICOCAL_NOPE"), std::string::npos);
  EXPECT_NE(source.error().message.find("icocal devices"), std::string::npos);
}

}  // namespace
}  // namespace icocal
