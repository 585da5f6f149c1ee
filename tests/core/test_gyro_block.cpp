// The calibration file's gyro block: written from a real gyro fit and read back bit for bit,
// old files without it still read, and a damaged block refused with the field named.
#include <gtest/gtest.h>

#include <string>

#include "core/files/calibration_file.hpp"
#include "core/files/gyro_block.hpp"
#include "tests/support/gyro_tour.hpp"

#ifndef ICOCAL_TEST_DATA_DIR
#error "ICOCAL_TEST_DATA_DIR must name tests/data"
#endif

namespace icocal {
namespace {

struct Fitted {
  CalibrationFile file;
  GyroFitResult gyro;
};

Fitted fittedFile() {
  const SimulatedSensor accel = SimulatedSensor::adxl345(41).withMemsImperfections();
  const SimulatedGyro gyro = SimulatedGyro::mems(41);
  const auto d = test_support::simulateGyroTour(accel, gyro, TourOptions{}, 4141);
  auto p = test_support::runGyroPipeline(d, accel.units, accel.pose_error_g);
  EXPECT_TRUE(p.accel_ok && p.gyro.ok());
  SensorIdentity id;
  id.name = "simulated 6-axis";
  id.input = accel.units;
  auto file = makeCalibrationFile(id, p.accel, p.found.windows);
  EXPECT_TRUE(file.ok()) << file.error().message;
  GyroUnits units;
  units.per_deg_s = 16.4;
  units.zero = Vec3(1, -2, 3);
  units.name = "counts";
  units.range_dps = 2000;
  auto block = makeGyroBlock(*p.gyro, units);
  EXPECT_TRUE(block.ok());
  file->gyro = *block;
  return {*file, *p.gyro};
}

TEST(GyroBlock, RoundTripsThroughTheCalibrationFile) {
  const Fitted f = fittedFile();
  const std::string text = formatCalibrationFile(f.file);
  auto back = parseCalibrationFile(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_TRUE(back->gyro.has_value());
  const GyroBlock& g = *back->gyro;
  EXPECT_EQ(g.calibration.toParams(), f.gyro.calibration.toParams());  // bit for bit
  EXPECT_EQ(g.standard_errors, f.gyro.standard_errors);
  EXPECT_EQ(g.determined_by_data, f.gyro.determined_by_data);
  EXPECT_EQ(g.units.name, "counts");
  EXPECT_EQ(g.units.per_deg_s, 16.4);
  EXPECT_EQ(g.units.range_dps, 2000.0);
  EXPECT_EQ(g.turns, f.gyro.turns);
  EXPECT_EQ(formatCalibrationFile(*back), text);
  // A raw reading in counts is calibrated to °/s through the block's units.
  const std::array<float, 3> raw{17.4f, -2.0f, 3.0f};  // 1 °/s on x before calibration
  const Vec3 expected = f.gyro.calibration.apply(Vec3(1, 0, 0));
  EXPECT_LT((g.calibratedDegS(raw) - expected).norm(), 1e-5);
  const std::string shown = gyroBlockText(g);
  EXPECT_NE(shown.find("raw in counts (16.4 per °/s"), std::string::npos) << shown;
  EXPECT_NE(shown.find("RMS turn error"), std::string::npos);
}

TEST(GyroBlock, OldFilesWithoutItStillRead) {
  auto old = readCalibrationFile(std::string(ICOCAL_TEST_DATA_DIR) + "/golden.icocal.json");
  ASSERT_TRUE(old.ok()) << old.error().message;
  EXPECT_FALSE(old->gyro.has_value());
  EXPECT_EQ(calibrationFileToJson(*old).count("gyro"), 0u);
}

TEST(GyroBlock, ADamagedBlockIsRefusedNamingTheField) {
  const Fitted f = fittedFile();
  auto doc = calibrationFileToJson(f.file);
  doc["gyro"]["T"].erase(doc["gyro"]["T"].begin());
  auto bad = calibrationFileFromJson(doc);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("gyro.T has 8 elements"), std::string::npos)
      << bad.error().message;
  doc = calibrationFileToJson(f.file);
  doc["gyro"]["b"][1] = nullptr;
  bad = calibrationFileFromJson(doc);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("gyro.b[1] is null"), std::string::npos)
      << bad.error().message;
  doc = calibrationFileToJson(f.file);
  doc["gyro"].erase("per_deg_s");
  bad = calibrationFileFromJson(doc);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("gyro.per_deg_s is missing"), std::string::npos);
}

}  // namespace
}  // namespace icocal
