// The session journal: JSON lines fsynced per capture; reopening restores the session
// exactly; a kill -9 of the capturing process loses nothing that was captured.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "core/capture/journal.hpp"
#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"

namespace icocal {
namespace {

namespace fs = std::filesystem;

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("icocal-journal-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

SensorIdentity simulatedIdentity(const SimulatedSensor& sensor) {
  SensorIdentity id;
  id.name = "simulated ADXL345 (test)";
  id.serial = "SIM-0042";
  id.vid = 0x1234;
  id.pid = 0xabcd;
  id.profile = "adxl345";
  id.input = sensor.units;
  id.rate_hz = 100.0;
  return id;
}

void expectSameObservation(const Observation& a, const Observation& b) {
  EXPECT_EQ(a.mean, b.mean);  // bit for bit
  EXPECT_EQ(a.covariance, b.covariance);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.t_start, b.t_start);
  EXPECT_EQ(a.t_end, b.t_end);
  EXPECT_EQ(std::isnan(a.temperature), std::isnan(b.temperature));
  if (!std::isnan(a.temperature)) {
    EXPECT_EQ(a.temperature, b.temperature);
  }
  EXPECT_EQ(a.target, b.target);
}

void expectSameMetrics(const SessionSnapshot& a, const SessionSnapshot& b) {
  ASSERT_EQ(a.fit.has_value(), b.fit.has_value());
  ASSERT_EQ(a.poses.size(), b.poses.size());
  EXPECT_EQ(a.rank, b.rank);
  EXPECT_EQ(a.target_captured, b.target_captured);
  EXPECT_EQ(a.verdict.good_enough, b.verdict.good_enough);
  EXPECT_EQ(a.verdict.reasons, b.verdict.reasons);
  EXPECT_EQ(a.next_target, b.next_target);
  if (a.fit) {
    EXPECT_EQ(a.fit->calibration.S, b.fit->calibration.S);
    EXPECT_EQ(a.fit->calibration.O, b.fit->calibration.O);
    EXPECT_EQ(a.fit->standard_errors, b.fit->standard_errors);
    EXPECT_EQ(a.fit->design.d_efficiency, b.fit->design.d_efficiency);
    EXPECT_EQ(a.residual_rms_mg, b.residual_rms_mg);
  }
  for (std::size_t k = 0; k < a.poses.size(); ++k) {
    expectSameObservation(a.poses[k].observation, b.poses[k].observation);
    if (a.fit) {
      EXPECT_EQ(a.poses[k].residual_mg, b.poses[k].residual_mg);
      EXPECT_EQ(a.poses[k].loo_residual_mg, b.poses[k].loo_residual_mg);
      EXPECT_EQ(a.poses[k].outlier, b.poses[k].outlier);
    }
  }
}

TEST(JournalJson, DoublesRoundTripExactlyAndNanMeansUnknown) {
  Observation o;
  o.mean = Vec3(0.1, 1.0 / 3.0, -std::numeric_limits<double>::denorm_min());
  o.covariance << 1e-300, 2.5e-8, std::nextafter(1.0, 2.0), 2.5e-8, 1e-7, 0.0, 3.0, 0.0,
      std::numeric_limits<double>::max();
  o.samples = 123456789;
  o.t_start = 1734000000.123456789;
  o.t_end = o.t_start + 2.0;
  o.temperature = NAN;
  o.target = 11;
  const std::string text = toJson(o).dump();
  auto back = observationFromJson(nlohmann::json::parse(text));
  ASSERT_TRUE(back) << back.error().message;
  expectSameObservation(o, *back);
  o.temperature = 23.25;
  back = observationFromJson(nlohmann::json::parse(toJson(o).dump()));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->temperature, 23.25);
}

TEST(JournalJson, DeviceAndSettingsRoundTrip) {
  auto sensor = SimulatedSensor::adxl345(1);
  sensor.units.zero = Vec3(32768, 32768, 32760.5);
  sensor.units.range_g = INFINITY;
  const SensorIdentity id = simulatedIdentity(sensor);
  auto back = sensorIdentityFromJson(nlohmann::json::parse(toJson(id).dump()));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->name, id.name);
  EXPECT_EQ(back->serial, id.serial);
  EXPECT_EQ(back->vid, id.vid);
  EXPECT_EQ(back->pid, id.pid);
  EXPECT_EQ(back->profile, id.profile);
  EXPECT_EQ(back->input.zero, id.input.zero);
  EXPECT_EQ(back->input.sensitivity, id.input.sensitivity);
  EXPECT_TRUE(std::isinf(back->input.range_g));
  SessionOptions so;
  so.mode = CaptureMode::kManual;
  so.stillness.hold_s = 1.3;
  so.stillness.max_sd_g = 0.025;
  so.target_tolerance_deg = 12.5;
  so.fit.method = FitMethod::kClosedForm;
  so.verdict.reject_outliers = false;
  auto opts = sessionOptionsFromJson(nlohmann::json::parse(toJson(so).dump()));
  ASSERT_TRUE(opts) << opts.error().message;
  EXPECT_EQ(opts->mode, CaptureMode::kManual);
  EXPECT_EQ(opts->stillness.hold_s, 1.3);
  EXPECT_EQ(opts->stillness.max_sd_g, 0.025);
  EXPECT_EQ(opts->target_tolerance_deg, 12.5);
  EXPECT_EQ(opts->fit.method, FitMethod::kClosedForm);
  EXPECT_FALSE(opts->verdict.reject_outliers);
}

TEST(JournalJson, FieldsOutOfRangeAreRefusedNotCast) {
  nlohmann::json device = toJson(SensorIdentity{});
  device["vid"] = 1e300;
  EXPECT_FALSE(sensorIdentityFromJson(device));
  device["vid"] = 1;
  device["sensitivity"] = 0;
  EXPECT_FALSE(sensorIdentityFromJson(device));
  nlohmann::json settings = toJson(SessionOptions{});
  settings["fit"]["max_iterations"] = 1e40;
  EXPECT_FALSE(sessionOptionsFromJson(settings));
  settings = toJson(SessionOptions{});
  settings["mode"] = "sideways";
  EXPECT_FALSE(sessionOptionsFromJson(settings));
  nlohmann::json obs = toJson(Observation{});
  obs["samples"] = -3;
  EXPECT_FALSE(observationFromJson(obs));
  obs = toJson(Observation{});
  obs["target"] = 12;
  EXPECT_FALSE(observationFromJson(obs));
  obs = toJson(Observation{});
  obs["covariance"][1] = "x";
  EXPECT_FALSE(observationFromJson(obs));
}

TEST_F(JournalTest, ReopeningRestoresTheSessionExactly) {
  const auto sensor = SimulatedSensor::adxl345(31);
  TourOptions options;
  options.seed = 32;
  SimulatedTour tour(sensor, options);
  Session session(simulatedIdentity(sensor));
  const std::string file = path("s.jsonl");
  ASSERT_TRUE(session.startJournal(file));
  Sample s;
  int captures = 0;
  while (tour.next(s)) captures += session.feed(s) ? 1 : 0;
  ASSERT_EQ(captures, 12);
  ASSERT_TRUE(session.retake(4));  // journaled too
  ASSERT_TRUE(session.undo());
  const SessionSnapshot before = session.snapshot();
  EXPECT_EQ(before.journal_path, file);
  EXPECT_TRUE(before.journal_error.empty());

  // 1 header + 12 captures + retake + undo.
  std::ifstream in(file);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    ++lines;
    EXPECT_TRUE(nlohmann::json::accept(line)) << line;
  }
  EXPECT_EQ(lines, 15);

  auto reopened = Session::reopen(file);
  ASSERT_TRUE(reopened) << reopened.error().message;
  EXPECT_EQ(reopened->device().serial, "SIM-0042");
  EXPECT_EQ(reopened->device().input.sensitivity, 256.0);
  ASSERT_EQ(reopened->observations().size(), 10u);
  for (std::size_t k = 0; k < 10; ++k) {
    expectSameObservation(session.observations()[k], reopened->observations()[k]);
  }
  expectSameMetrics(before, reopened->snapshot());

  // Further changes are appended to the same file and survive another reopen.
  ASSERT_TRUE(reopened->clear());
  auto again = Session::reopen(file);
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->observations().empty());
}

TEST_F(JournalTest, AnExistingFileIsNotOverwritten) {
  const std::string file = path("exists.jsonl");
  { std::ofstream(file) << "precious\n"; }
  Session session;
  auto st = session.startJournal(file);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("already exists"), std::string::npos);
  std::ifstream in(file);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "precious");
}

TEST_F(JournalTest, ATruncatedLastLineIsIgnoredAndRepairedOnAppend) {
  const std::string file = path("cut.jsonl");
  Session session;
  ASSERT_TRUE(session.startJournal(file));
  Observation o;
  o.mean = Vec3(0.1, 0.2, 0.97);
  o.samples = 200;
  ASSERT_TRUE(session.addObservation(o));
  { std::ofstream(file, std::ios::app) << "{\"op\":\"capture\",\"observation\":{\"mean\":[0.1,"; }
  auto contents = Journal::read(file);
  ASSERT_TRUE(contents) << contents.error().message;
  EXPECT_TRUE(contents->truncated_last_line);
  EXPECT_EQ(contents->entries.size(), 1u);
  auto reopened = Session::reopen(file);
  ASSERT_TRUE(reopened) << reopened.error().message;
  ASSERT_EQ(reopened->observations().size(), 1u);
  o.mean = Vec3(-0.9, 0.1, 0.3);
  ASSERT_TRUE(reopened->addObservation(o));
  auto after = Journal::read(file);
  ASSERT_TRUE(after) << after.error().message;
  EXPECT_FALSE(after->truncated_last_line);
  EXPECT_EQ(after->entries.size(), 2u);
}

TEST_F(JournalTest, ADamagedOrForeignFileIsRefusedWithTheLine) {
  const std::string file = path("bad.jsonl");
  Session session;
  ASSERT_TRUE(session.startJournal(file));
  Observation o;
  o.samples = 10;
  ASSERT_TRUE(session.addObservation(o));
  { std::ofstream(file, std::ios::app) << "garbage\n{\"op\":\"undo\"}\n"; }
  auto r = Session::reopen(file);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("line 3"), std::string::npos) << r.error().message;

  const std::string foreign = path("foreign.json");
  { std::ofstream(foreign) << "{\"S\": [[1,0,0],[0,1,0],[0,0,1]]}\n"; }
  auto f = Session::reopen(foreign);
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("not an icocal session file"), std::string::npos);
  EXPECT_FALSE(Session::reopen(path("missing.jsonl")));
  const std::string empty = path("empty.jsonl");
  { std::ofstream{empty}; }
  EXPECT_FALSE(Session::reopen(empty));
}

// The child captures a simulated tour into a journal, slowly, and reports each capture (pose
// count, then its mean to 17 digits) on a pipe only after feed() returned, i.e. after the
// journal line was fsynced. The parent kills it with SIGKILL in mid-session.
[[noreturn]] void captureUntilKilled(const std::string& file, int report_fd) {
  const auto sensor = SimulatedSensor::adxl345(41);
  TourOptions options;
  options.seed = 42;
  SimulatedTour tour(sensor, options);
  Session session(simulatedIdentity(sensor));
  if (!session.startJournal(file)) _exit(3);
  Sample s;
  std::size_t k = 0;
  while (tour.next(s)) {
    if (session.feed(s)) {
      const Observation& o = session.observations().back();
      char line[256];
      const int n =
          std::snprintf(line, sizeof line, "%zu %.17g %.17g %.17g\n", session.observations().size(),
                        o.mean.x(), o.mean.y(), o.mean.z());
      if (::write(report_fd, line, static_cast<std::size_t>(n)) != n) _exit(4);
    }
    if (++k % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (;;) ::pause();  // never finishes by itself: only the kill ends it
}

TEST_F(JournalTest, AKillDashNineInMidSessionLosesNothingCaptured) {
  const std::string file = path("killed.jsonl");
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    captureUntilKilled(file, fds[1]);
  }
  ::close(fds[1]);
  // Read reports until the sixth capture, then kill.
  FILE* reports = ::fdopen(fds[0], "r");
  ASSERT_NE(reports, nullptr);
  std::vector<Vec3> reported;
  char line[256];
  while (reported.size() < 6 && std::fgets(line, sizeof line, reports)) {
    std::size_t count = 0;
    Vec3 m;
    ASSERT_EQ(std::sscanf(line, "%zu %lf %lf %lf", &count, &m.x(), &m.y(), &m.z()), 4);
    EXPECT_EQ(count, reported.size() + 1);
    reported.push_back(m);
  }
  ASSERT_EQ(reported.size(), 6u);
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  std::fclose(reports);

  auto reopened = Session::reopen(file);
  ASSERT_TRUE(reopened) << reopened.error().message;
  const auto obs = reopened->observations();
  ASSERT_GE(obs.size(), reported.size());  // every reported capture is there
  EXPECT_LT(obs.size(), 12u);              // and the kill really came in mid-session
  for (std::size_t k = 0; k < reported.size(); ++k) EXPECT_EQ(obs[k].mean, reported[k]) << k;

  // Reopening gives the same metrics as a session built from the same observations.
  Session rebuilt(reopened->device(), reopened->options());
  for (const Observation& o : obs) ASSERT_TRUE(rebuilt.addObservation(o));
  expectSameMetrics(rebuilt.snapshot(), reopened->snapshot());
  auto twice = Session::reopen(file);
  ASSERT_TRUE(twice);
  expectSameMetrics(reopened->snapshot(), twice->snapshot());
}

}  // namespace
}  // namespace icocal
