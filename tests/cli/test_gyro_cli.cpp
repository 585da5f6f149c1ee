// `icocal calibrate` on a 6-axis recording: the gyro block in text and JSON, --gyro-scale and
// --gyro-zero for counts, --no-gyro, and an accelerometer-only file without a gyro block.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/cli_test.hpp"
#include "tests/support/gyro_tour.hpp"

namespace icocal {
namespace {

class GyroCli : public test_support::CliTest {
 protected:
  // A simulated tour as CSV: accelerometer in counts (256 per g), gyro in counts of 16.4 per
  // °/s about a zero of 10 (an MPU-6050 at ±2000 °/s).
  std::string writeTour(const std::string& name, bool with_gyro) {
    const test_support::GyroTourData d =
        test_support::simulateGyroTour(accel_, gyro_, TourOptions{}, 31);
    const std::string p = path(name);
    std::ofstream out(p);
    out << (with_gyro ? "t,x,y,z,gx,gy,gz\n" : "t,x,y,z\n");
    char line[200];
    for (std::size_t i = 0; i < d.samples.size(); ++i) {
      const Sample& s = d.samples[i];
      std::snprintf(line, sizeof line, "%.4f,%.0f,%.0f,%.0f", s.t, s.axes[0], s.axes[1],
                    s.axes[2]);
      out << line;
      if (with_gyro) {
        for (int a = 0; a < 3; ++a) {
          std::snprintf(line, sizeof line, ",%.0f", 10.0 + 16.4 * double(d.gyro[i][std::size_t(a)]));
          out << line;
        }
      }
      out << "\n";
    }
    return p;
  }
  SimulatedSensor accel_ = SimulatedSensor::adxl345(21).withMemsImperfections();
  SimulatedGyro gyro_ = SimulatedGyro::mems(21);
};

TEST_F(GyroCli, CalibratePrintsAndWritesTheGyroBlock) {
  const std::string csv = writeTour("tour.csv", true);
  const auto r = icocal("calibrate --input " + csv +
                        " --scale 256 --gyro-scale 16.4 --gyro-zero 10 --json");
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("gyro")) << r.out;
  const auto& g = j["gyro"];
  ASSERT_FALSE(g.contains("error")) << g.dump(2);
  EXPECT_EQ(g["input_units"], "counts");
  EXPECT_EQ(g["units"], "°/s");
  EXPECT_EQ(g["turns"], 11);
  ASSERT_EQ(g["T"].size(), 9u);
  ASSERT_EQ(g["determined_by_data"].size(), 12u);
  const GyroParams truth = gyro_.truth.toParams();
  for (int k = 0; k < 9; ++k) {
    const double se = g["stderr"]["T"][std::size_t(k)];
    EXPECT_LT(std::abs(double(g["T"][std::size_t(k)]) - truth(k)), 3 * se) << kGyroParameterNames[k];
  }
  for (int a = 0; a < 3; ++a) {
    const double se = g["stderr"]["b"][std::size_t(a)];
    EXPECT_LT(std::abs(double(g["b"][std::size_t(a)]) - truth(9 + a)), 3 * se) << a;
  }
  EXPECT_GT(double(g["rms_turn_error_deg"]["before"]), 5.0);
  EXPECT_LT(double(g["rms_turn_error_deg"]["after"]), 0.6);
  EXPECT_TRUE(g["held"].empty());

  const auto text =
      icocal("calibrate --input " + csv + " --scale 256 --gyro-scale 16.4 --gyro-zero 10");
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("Gyroscope Ω = T (W + b), rates in °/s (input in counts"),
            std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("RMS turn error"), std::string::npos);
  EXPECT_NE(text.out.find("°/s"), std::string::npos);

  // The calibration file carries the gyro block, and info shows it.
  const std::string cal = path("tour.icocal.json");
  const auto written = icocal("calibrate --input " + csv +
                              " --scale 256 --gyro-scale 16.4 --gyro-zero 10 --out " + cal);
  ASSERT_EQ(written.status, 0) << written.err;
  const auto file = nlohmann::json::parse(test_support::slurp(cal));
  ASSERT_TRUE(file.contains("gyro"));
  EXPECT_EQ(file["gyro"]["T"], g["T"]);
  EXPECT_EQ(file["gyro"]["per_deg_s"], 16.4);
  const auto info = icocal("info " + cal);
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("Gyroscope   Ω = T (W + b), °/s; raw in counts"), std::string::npos)
      << info.out;

  const auto skipped = icocal("calibrate --input " + csv + " --scale 256 --no-gyro --json");
  ASSERT_EQ(skipped.status, 0) << skipped.err;
  EXPECT_FALSE(nlohmann::json::parse(skipped.out).contains("gyro"));
}

TEST_F(GyroCli, AccelerometerOnlyRecordingHasNoGyroBlock) {
  const std::string csv = writeTour("accel.csv", false);
  const auto r = icocal("calibrate --input " + csv + " --scale 256 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out).contains("gyro"));
  const auto text = icocal("calibrate --input " + csv + " --scale 256");
  EXPECT_EQ(text.out.find("Gyroscope"), std::string::npos);
}

TEST_F(GyroCli, RefusesAGyroScaleThatIsNotPositive) {
  const std::string csv = writeTour("bad.csv", true);
  const auto r = icocal("calibrate --input " + csv + " --gyro-scale -3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--gyro-scale must be a positive number"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace icocal
