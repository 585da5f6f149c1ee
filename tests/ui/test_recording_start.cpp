// "Start from a recording" without a window: the CaptureController reads a real .cwa file on
// disk (a day of a simulated wrist, written by icocal's own .cwa writer) beside the UI thread,
// shows its progress, starts the session from its still bouts, guides only the desk targets
// they miss, and saves a calibration that records both sources and the temperature term.
// Cancelling and a file that is not a recording leave the session as it was.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <Eigen/Dense>

#include "core/capture/free_living.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/cwa_writer.hpp"
#include "core/model/design.hpp"
#include "ui/control/capture_controller.hpp"

namespace icocal::ui {
namespace {

using namespace std::chrono_literals;

std::filesystem::path tempDir(const char* name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("icocal_recstart_" + std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Days of a simulated AX3 on a wrist at 12.5 Hz, as a .cwa file.
std::string writeWristDay(const std::filesystem::path& dir, std::uint64_t seed, double days = 1.0) {
  FreeLivingOptions fo;
  fo.days = days;
  fo.rate_hz = 12.5;
  fo.seed = seed;
  FreeLivingSimulator sim(FreeLivingSimulator::randomTruth(seed), fo);
  CwaWriterOptions w;
  w.rate_hz = fo.rate_hz;
  w.range_g = fo.range_g;
  const std::string path = (dir / "wrist.cwa").string();
  auto writer = CwaWriter::create(path, w);
  EXPECT_TRUE(writer) << writer.error().message;
  Sample s;
  while (sim.next(s)) EXPECT_TRUE((*writer)->add(s));
  EXPECT_TRUE((*writer)->close());
  return path;
}

AppOptions quietOptions() {
  AppOptions o;
  o.source = "none";
  o.ephemeral = true;
  return o;
}

/// Runs frames until the recording is read (or 120 s pass); true when it finished.
bool waitForRecording(CaptureController& c, AppState& s, bool* saw_progress = nullptr) {
  const auto end = std::chrono::steady_clock::now() + 120s;
  while (std::chrono::steady_clock::now() < end) {
    c.update(s);
    c.apply(s);
    if (saw_progress && s.recording.running && s.recording.progress > 0) *saw_progress = true;
    if (!s.recording.running) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(RecordingStart, AWristDayStartsTheSessionAndTheDeskTopsItUp) {
  const auto dir = tempDir("day");
  const std::string cwa = writeWristDay(dir, 5, 0.5);
  AppState s;
  CaptureController c(quietOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  s.request(Action::kStartFromRecording, cwa);
  c.apply(s);
  EXPECT_TRUE(s.recording.running);
  EXPECT_EQ(s.recording.reading, "wrist.cwa");
  bool saw_progress = false;
  ASSERT_TRUE(waitForRecording(c, s, &saw_progress));
  EXPECT_TRUE(saw_progress) << "the progress bar moved";
  ASSERT_FALSE(s.recording.summary.empty()) << s.notice;
  EXPECT_NE(s.recording.summary.find("wrist.cwa: "), std::string::npos) << s.recording.summary;
  EXPECT_NE(s.recording.summary.find("D-efficiency"), std::string::npos) << s.recording.summary;
  const SessionSnapshot& snap = s.snapshot;
  ASSERT_GT(snap.recording_bouts, 9u);
  EXPECT_EQ(s.sphere.recording.size(), snap.recording_bouts) << "the bouts are on the sphere";
  EXPECT_EQ(s.sphere.design.size(), snap.recording_bouts) << "and in the heat map's design";

  // The desk top-up: take exactly the targets the recording does not cover.
  const auto& base = *c.session().recording();
  std::vector<int> wanted;
  for (int k = 0; k < kTargetCount; ++k)
    if (!snap.target_from_recording[static_cast<std::size_t>(k)]) wanted.push_back(k);
  EXPECT_EQ(wanted.size(), base.top_up_targets.size());
  if (!wanted.empty()) {
    ASSERT_TRUE(snap.next_target.has_value());
    EXPECT_FALSE(snap.target_from_recording[static_cast<std::size_t>(*snap.next_target)]);
  }
  // Desk poses read by the same sensor (its truth, at the recording's reference temperature).
  const TemperatureCalibration truth = FreeLivingSimulator::randomTruth(5);
  for (int k : wanted) {
    Observation o;
    o.target = k;
    o.samples = 200;
    o.covariance = Mat3::Identity() * 1e-8;
    o.mean = truth.base.S.inverse() * icosahedronTargets()[static_cast<std::size_t>(k)] -
             truth.base.O - truth.K * (base.reference_c - truth.reference_c);
    ASSERT_TRUE(c.session().addObservation(o));
  }
  c.update(s);
  ASSERT_TRUE(s.snapshot.fit.has_value()) << s.snapshot.no_fit_reason;
  EXPECT_EQ(s.snapshot.fit->residuals_g.size(), snap.recording_bouts + wanted.size());

  const std::string saved = (dir / "both.icocal.json").string();
  s.settings.gravity = {GravityChoice::Mode::kValue, 9.8127, 0.0, 0.0};
  c.update(s);
  s.request(Action::kExport, saved, static_cast<int>(ExportFormat::kCalibrationFile));
  c.apply(s);
  ASSERT_TRUE(s.export_ok) << s.export_message;
  std::ifstream in(saved);
  std::stringstream text;
  text << in.rdbuf();
  auto file = parseCalibrationFile(text.str());
  ASSERT_TRUE(file) << file.error().message;
  ASSERT_EQ(file->sources.size(), 2u);
  EXPECT_EQ(file->sources[0].kind, "free-living");
  EXPECT_EQ(file->sources[0].input, "wrist.cwa");
  EXPECT_EQ(file->sources[0].observations, snap.recording_bouts);
  EXPECT_GT(file->sources[0].hours, 10.0);
  EXPECT_EQ(file->sources[1].kind, "desk");
  EXPECT_EQ(file->sources[1].observations, wanted.size());
  EXPECT_EQ(file->observations.size(), snap.recording_bouts + wanted.size());
  EXPECT_EQ(file->temperature.has_value(), base.has_temperature);
  // The local gravity set in the app is recorded with the recording's bouts too.
  EXPECT_TRUE(file->gravity.set);
  EXPECT_EQ(file->gravity.g_m_s2, 9.8127);
  EXPECT_EQ(file->gravity.source, "given by the user");

  s.request(Action::kForgetRecording);
  c.apply(s);
  c.update(s);
  EXPECT_EQ(s.snapshot.recording_bouts, 0u);
  EXPECT_TRUE(s.recording.summary.empty());
  EXPECT_EQ(s.snapshot.poses.size(), wanted.size()) << "the desk poses stay";
}

TEST(RecordingStart, CancelAndABadFileLeaveTheSessionAsItWas) {
  const auto dir = tempDir("bad");
  AppState s;
  CaptureController c(quietOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  const std::string junk = (dir / "notes.cwa").string();
  std::ofstream(junk) << "this is not a recording\n";
  s.request(Action::kStartFromRecording, junk);
  c.apply(s);
  ASSERT_TRUE(waitForRecording(c, s));
  EXPECT_TRUE(s.recording.summary.empty());
  EXPECT_EQ(s.snapshot.recording_bouts, 0u);
  EXPECT_NE(s.notice.find("notes.cwa"), std::string::npos)
      << "the error names the file: " << s.notice;

  const std::string week = writeWristDay(dir, 6, 0.5);
  s.request(Action::kStartFromRecording, week);
  c.apply(s);
  s.request(Action::kCancelRecording);
  c.apply(s);
  ASSERT_TRUE(waitForRecording(c, s));
  EXPECT_EQ(s.snapshot.recording_bouts, 0u);
  EXPECT_NE(s.notice.find("cancelled"), std::string::npos) << s.notice;
}

}  // namespace
}  // namespace icocal::ui
