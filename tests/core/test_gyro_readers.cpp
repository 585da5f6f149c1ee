// The gyroscope part of recordings: CSV gx,gy,gz columns (°/s, rad/s, counts with their zero),
// the AX6 .cwa through RecordingReader, and what a reader does when not asked for the gyro.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "core/files/recording.hpp"

#ifndef ICOCAL_TEST_DATA_DIR
#error "ICOCAL_TEST_DATA_DIR must name tests/data"
#endif

namespace icocal {
namespace {

std::string writeFile(const std::string& name, const std::string& contents) {
  const std::string path = testing::TempDir() + "icocal_gyro_reader_" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << contents;
  EXPECT_TRUE(out.good()) << path;
  return path;
}

struct Read {
  std::vector<Sample> samples;
  std::vector<std::array<float, 3>> gyro;
  std::size_t without_gyro = 0;  // samples for which gyro() was nullptr
};

Read readAll(RecordingReader& r) {
  Read out;
  Sample s;
  while (r.next(s)) {
    out.samples.push_back(s);
    if (const auto* g = r.gyro())
      out.gyro.push_back(*g);
    else
      ++out.without_gyro;
  }
  return out;
}

ReaderOptions keep() {
  ReaderOptions o;
  o.keep_gyroscope = true;
  return o;
}

TEST(GyroRecording, CsvColumnsInDegreesPerSecond) {
  const auto path = writeFile("dps.csv",
                              "t,x,y,z,gx,gy,gz,temp\n"
                              "0.00,0.01,0.02,1.00,1.5,-2.25,0.125,21.5\n"
                              "0.01,0.01,0.02,1.00,,nan,3,21.5\n"
                              "0.02,0.01,0.02,1.00,4,5,6,21.5\n");
  auto r = RecordingReader::open(path, keep());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->info().has_gyroscope);
  EXPECT_EQ(r->info().gyro_units.name, "°/s");
  EXPECT_EQ(r->layout().gyro_columns[0], 4);
  const Read d = readAll(*r);
  ASSERT_EQ(d.gyro.size(), 3u);
  EXPECT_EQ(d.without_gyro, 0u);
  EXPECT_FLOAT_EQ(d.gyro[0][0], 1.5f);
  EXPECT_FLOAT_EQ(d.gyro[0][1], -2.25f);
  EXPECT_FLOAT_EQ(d.gyro[0][2], 0.125f);
  EXPECT_TRUE(std::isnan(d.gyro[1][0]));  // an empty field: unknown, the row is kept
  EXPECT_TRUE(std::isnan(d.gyro[1][1]));
  EXPECT_FLOAT_EQ(d.gyro[2][2], 6.0f);
  EXPECT_EQ(r->malformedCount(), 0u);
  const Vec3 w = r->info().gyro_units.toDegS(d.gyro[2]);
  EXPECT_DOUBLE_EQ(w.x(), 4.0);
}

TEST(GyroRecording, NotAskedForTheGyroTheColumnsAreNotParsed) {
  // A gyro field that is not a number does not matter when the gyro is not read.
  const auto path = writeFile("skip.csv",
                              "t,x,y,z,gx,gy,gz\n"
                              "0.00,0.01,0.02,1.00,a,b,c\n");
  auto plain = RecordingReader::open(path);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_TRUE(plain->info().has_gyroscope);
  const Read d = readAll(*plain);
  EXPECT_EQ(d.samples.size(), 1u);
  EXPECT_TRUE(d.gyro.empty());
  // Asked for, the same row is malformed, with the column named.
  auto kept = RecordingReader::open(path, keep());
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ(readAll(*kept).samples.size(), 0u);
  ASSERT_EQ(kept->malformedRows().size(), 1u);
  EXPECT_NE(kept->malformedRows()[0].reason.find("'gx'"), std::string::npos)
      << kept->malformedRows()[0].reason;
}

TEST(GyroRecording, RadiansPerSecondFromTheColumnName) {
  const auto path = writeFile("rad.csv",
                              "t,x,y,z,gx [rad/s],gy [rad/s],gz [rad/s]\n"
                              "0,0,0,1,0.5,-1,3.14159265\n");
  auto r = RecordingReader::open(path, keep());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->info().gyro_units.name, "rad/s");
  const Read d = readAll(*r);
  ASSERT_EQ(d.gyro.size(), 1u);
  const Vec3 w = r->info().gyro_units.toDegS(d.gyro[0]);
  EXPECT_NEAR(w.x(), 28.6478898, 1e-5);
  EXPECT_NEAR(w.y(), -57.2957795, 1e-5);
  EXPECT_NEAR(w.z(), 180.0, 1e-4);
}

TEST(GyroRecording, CountsWithScaleAndZeroFromTheHeader) {
  const auto path = writeFile("counts.csv",
                              "# icocal recording\n"
                              "# gyro_units: counts\n"
                              "# gyro_per_deg_s: 16.4\n"
                              "# gyro_zero: 100,-50,0\n"
                              "# gyro_range_dps: 2000\n"
                              "t,x,y,z,gx,gy,gz,flags\n"
                              "0,0,0,256,264,-214,1640,0\n");
  auto r = RecordingReader::open(path, keep());
  ASSERT_TRUE(r.ok()) << r.error().message;
  const GyroUnits& u = r->info().gyro_units;
  EXPECT_EQ(u.name, "counts");
  EXPECT_DOUBLE_EQ(u.per_deg_s, 16.4);
  EXPECT_DOUBLE_EQ(u.range_dps, 2000.0);
  const Read d = readAll(*r);
  ASSERT_EQ(d.gyro.size(), 1u);
  const Vec3 w = u.toDegS(d.gyro[0]);
  EXPECT_NEAR(w.x(), 10.0, 1e-9);
  EXPECT_NEAR(w.y(), -10.0, 1e-9);
  EXPECT_NEAR(w.z(), 100.0, 1e-9);
}

TEST(GyroRecording, RefusesTwoOfThreeGyroColumns) {
  const auto path = writeFile("two.csv", "t,x,y,z,gx,gy\n0,0,0,1,1,2\n");
  auto r = RecordingReader::open(path, keep());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("2 of the three gyroscope columns"), std::string::npos)
      << r.error().message;
}

TEST(GyroRecording, AccelerometerOnlyFileHasNoGyro) {
  const auto path = writeFile("accel.csv", "t,x,y,z\n0,0,0,1\n0.01,0,0,1\n");
  auto r = RecordingReader::open(path, keep());
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->info().has_gyroscope);
  const Read d = readAll(*r);
  EXPECT_EQ(d.without_gyro, 2u);
}

TEST(GyroRecording, Ax6CwaServesItsGyroscopeSampleBySample) {
  // formats.md §4: ggirread_ax6_testfile.cwa, ±250 °/s; first gyro readings (°/s).
  const std::string path = std::string(ICOCAL_TEST_DATA_DIR) + "/ggirread_ax6_testfile.cwa";
  auto r = RecordingReader::open(path, keep());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->info().has_gyroscope);
  EXPECT_EQ(r->info().gyro_units.name, "°/s");
  EXPECT_DOUBLE_EQ(r->info().gyro_units.range_dps, 250.0);
  const Read d = readAll(*r);
  EXPECT_EQ(d.samples.size(), 11320u);
  ASSERT_EQ(d.gyro.size(), 11320u);
  const double first[3][3] = {
      {0.2747, -0.5035, 15.7700}, {0.2823, -0.4807, 15.7928}, {0.2747, -0.5035, 15.7700}};
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(d.gyro[std::size_t(i)][std::size_t(a)], first[i][a], 5e-5);
  // nextBlock hands over the same readings as next().
  auto blocks = RecordingReader::open(path, keep());
  ASSERT_TRUE(blocks.ok());
  std::vector<Sample> block;
  std::size_t at = 0;
  while (blocks->nextBlock(block)) {
    const auto g = blocks->blockGyro();
    ASSERT_EQ(g.size(), block.size());
    for (std::size_t i = 0; i < g.size(); ++i, ++at) ASSERT_EQ(g[i], d.gyro[at]) << at;
  }
  EXPECT_EQ(at, d.gyro.size());
}

}  // namespace
}  // namespace icocal
