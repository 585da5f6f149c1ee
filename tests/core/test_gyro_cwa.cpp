// An AX6 .cwa written by icocal's writer from a simulated 6-axis tour with known gyro errors,
// read back through RecordingReader (the gyroscope beside each sample) and calibrated: T and b
// within 3 SE of the truth, the RMS turn error down to the noise.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/files/cwa_writer.hpp"
#include "core/files/recording.hpp"
#include "tests/support/gyro_tour.hpp"

namespace icocal {
namespace {

TEST(GyroCwa, Ax6FileWithKnownGyroErrorsIsReadBackAndCalibrated) {
  const SimulatedSensor accel = SimulatedSensor::adxl345(11).withMemsImperfections();
  const SimulatedGyro gyro = SimulatedGyro::mems(11);
  const test_support::GyroTourData d =
      test_support::simulateGyroTour(accel, gyro, TourOptions{}, 2024);
  const std::string path = testing::TempDir() + "icocal_gyro_tour_ax6.cwa";
  CwaWriterOptions o;
  o.device = CwaWriterOptions::Device::kAx6;
  o.packing = CwaWriterOptions::Packing::kInt16;
  o.gyroscope = true;
  o.range_g = 8.0;
  o.gyro_range_dps = 500;
  {
    auto w = CwaWriter::create(path, o);
    ASSERT_TRUE(w.ok()) << w.error().message;
    constexpr double kT0 = 1.7e9;  // 2023-11-14: the writer takes Unix time
    for (std::size_t i = 0; i < d.samples.size(); ++i) {
      Sample s = d.samples[i];
      const Vec3 g = accel.units.toG(s);
      s.axes = {g.x(), g.y(), g.z()};
      s.t += kT0;
      ASSERT_TRUE((*w)->add(s, d.gyro[i]).ok());
    }
    ASSERT_TRUE((*w)->close().ok());
  }
  ReaderOptions ro;
  ro.keep_gyroscope = true;
  auto reader = RecordingReader::open(path, ro);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  ASSERT_TRUE(reader->info().has_gyroscope);
  EXPECT_DOUBLE_EQ(reader->info().gyro_units.range_dps, 500.0);
  StillnessOptions still;
  still.hold_s = 1.0;
  GyroTrack track;
  const StillWindows found = findStillWindowsAndTurns(
      [&](Sample& s) { return reader->next(s); }, [&] { return reader->gyro(); }, still,
      reader->info().units, reader->info().gyro_units, track);
  ASSERT_EQ(found.windows.size(), 12u);
  ASSERT_EQ(track.turns.size(), 11u);
  FitOptions fo;
  fo.pose_model_error_g = accel.pose_error_g;
  const auto fit = fitCalibration(found.windows, fo);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const GravityDirections g =
      gravityDirections(fit->calibration, fit->covariance, found.windows, accel.pose_error_g);
  const auto gf = fitGyroscope(track.stills, g, track.turns);
  ASSERT_TRUE(gf.ok()) << gf.error().message;
  const GyroParams e = gf->calibration.toParams() - gyro.truth.toParams();
  for (int j = 0; j < kGyroParameterCount; ++j)
    EXPECT_LT(std::abs(e(j)), 3 * gf->standard_errors(j))
        << kGyroParameterNames[j] << " " << gf->calibration.toParams()(j) << " vs "
        << gyro.truth.toParams()(j) << " ± " << gf->standard_errors(j);
  EXPECT_TRUE(gf->held_names.empty());
  EXPECT_GT(gf->rms_turn_error_before_deg, 5.0);
  EXPECT_LT(gf->rms_turn_error_after_deg, 1.5 * gf->rms_turn_noise_deg);
}

}  // namespace
}  // namespace icocal
