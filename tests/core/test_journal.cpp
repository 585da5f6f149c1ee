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
#include <random>
#include <sstream>
#include <thread>

#include "core/capture/journal.hpp"
#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"
#include "core/model/design.hpp"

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

// Every field is range-checked before it is cast, and the error names it.
TEST(JournalJson, EveryFieldIsRangeCheckedAndNamed) {
  auto message = [](const auto& result) {
    return result ? std::string("(accepted)") : result.error().message;
  };
  nlohmann::json obs = toJson(Observation{});
  obs["target"] = 4294967296.0;  // as a double
  EXPECT_NE(message(observationFromJson(obs)).find("field 'target'"), std::string::npos);
  obs["target"] = std::uint64_t{4294967296};  // 2^32: get<int>() gives 0, a valid target
  EXPECT_NE(message(observationFromJson(obs)).find("field 'target'"), std::string::npos);
  obs = toJson(Observation{});
  obs["samples"] = std::uint64_t{1} << 60;
  EXPECT_NE(message(observationFromJson(obs)).find("field 'samples'"), std::string::npos);
  obs = toJson(Observation{});
  obs["covariance"][0][0] = -1e-6;
  EXPECT_NE(message(observationFromJson(obs)).find("covariance[0][0]"), std::string::npos);
  obs = toJson(Observation{});
  obs["t_start"] = 5.0;
  obs["t_end"] = 1.0;
  EXPECT_NE(message(observationFromJson(obs)).find("'t_end'"), std::string::npos);

  nlohmann::json device = toJson(SensorIdentity{});
  device["sensitivity"] = -256;
  EXPECT_EQ(message(sensorIdentityFromJson(device)),
            "field 'device.sensitivity' must be greater than 0 (got -256)");
  device = toJson(SensorIdentity{});
  device["vid"] = std::uint64_t{65536} + 0x1209;  // would wrap to 0x1209 as uint16
  EXPECT_NE(message(sensorIdentityFromJson(device)).find("field 'device.vid'"), std::string::npos);
  device = toJson(SensorIdentity{});
  device["rate_hz"] = -100;
  EXPECT_NE(message(sensorIdentityFromJson(device)).find("'device.rate_hz'"), std::string::npos);

  const std::pair<const char*, const char*> bad[] = {
      {"/fit/fallback_sigma_g", "settings.fit.fallback_sigma_g"},
      {"/target_tolerance_deg", "settings.target_tolerance_deg"},
      {"/rearm_turn_deg", "settings.rearm_turn_deg"},
      {"/stillness/max_sd_g", "settings.stillness.max_sd_g"},
      {"/stillness/max_gap_s", "settings.stillness.max_gap_s"},
      {"/verdict/outlier_family_alpha", "settings.verdict.outlier_family_alpha"},
      {"/fit/tolerance", "settings.fit.tolerance"},
      {"/verdict/max_scale_stderr", "settings.verdict.max_scale_stderr"},
  };
  for (const auto& [pointer, name] : bad) {
    for (double value : {0.0, -1.0}) {
      nlohmann::json settings = toJson(SessionOptions{});
      settings[nlohmann::json::json_pointer(pointer)] = value;
      EXPECT_NE(message(sessionOptionsFromJson(settings)).find(std::string("field '") + name),
                std::string::npos)
          << pointer << " = " << value;
    }
  }
  nlohmann::json settings = toJson(SessionOptions{});
  settings["fit"]["max_iterations"] = std::uint64_t{4294967297};  // wraps to 1 as int
  EXPECT_NE(message(sessionOptionsFromJson(settings)).find("settings.fit.max_iterations"),
            std::string::npos);
  settings = toJson(SessionOptions{});
  settings["fit"]["pose_model_error_g"] = -0.001;
  EXPECT_NE(message(sessionOptionsFromJson(settings)).find("settings.fit.pose_model_error_g"),
            std::string::npos);
  settings = toJson(SessionOptions{});
  settings["verdict"]["outlier_prior_dof"] = -1;
  EXPECT_NE(message(sessionOptionsFromJson(settings)).find("settings.verdict.outlier_prior_dof"),
            std::string::npos);
  settings = toJson(SessionOptions{});
  settings["verdict"]["min_d_efficiency"] = 1.5;
  EXPECT_NE(message(sessionOptionsFromJson(settings)).find("settings.verdict.min_d_efficiency"),
            std::string::npos);
}

TEST_F(JournalTest, ReopeningRestoresTheSessionExactly) {
  const auto sensor = SimulatedSensor::adxl345(31);
  TourOptions options;
  options.seed = 32;
  options.order = {3, 8, 0, 11, 5, 6, 1, 10, 4, 9, 2, 7};  // spread out, as the app asks
  options.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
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

/// A recording's base as File → Start from a recording makes it: 8 still bouts moved to
/// T0 = 25 °C with a temperature term, three desk targets still worth taking.
RecordingBase simulatedBase(const SimulatedSensor& sensor, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  RecordingBase b;
  b.label = "wrist week.cwa";
  b.hours = 36.5;
  for (int k = 0; k < 8; ++k) {
    Observation o =
        simulatedPose(sensor, Vec3(n(rng), n(rng), n(rng)).normalized(), 1000, 100.0, rng);
    o.temperature = 20.0 + k;
    o.t_start = 3600.0 * k;
    o.t_end = o.t_start + 10.0;
    b.bouts.push_back(o);
  }
  b.top_up_targets = {0, 3, 7};
  b.d_efficiency = 0.8125;
  b.has_temperature = true;
  b.k_g_per_c = Vec3(2e-4, -1e-4, 3e-4);
  b.k_stderr_g_per_c = Vec3(2e-5, 3e-5, 4e-5);
  b.reference_c = 25.0;
  return b;
}

TEST_F(JournalTest, AStartFromARecordingIsJournaledAndReopened) {
  // A session killed after File → Start from a recording reopens with the recording's bouts
  // in its fit, not with the desk poses alone (a different calibration, silently).
  const auto sensor = SimulatedSensor::adxl345(33);
  Session session(simulatedIdentity(sensor));
  const std::string file = path("base.jsonl");
  ASSERT_TRUE(session.startJournal(file));
  const RecordingBase base = simulatedBase(sensor, 34);
  session.startFromRecording(base);
  std::mt19937_64 rng(35);
  for (int t : {0, 3, 7, 1, 5}) {
    Observation o =
        simulatedPose(sensor, icosahedronTargets()[static_cast<std::size_t>(t)], 200, 100.0, rng);
    o.target = t;
    o.temperature = 23.0;
    ASSERT_TRUE(session.addObservation(o));
  }
  const SessionSnapshot before = session.snapshot();
  ASSERT_TRUE(before.fit.has_value()) << ::testing::PrintToString(before.verdict.reasons);
  EXPECT_TRUE(before.journal_error.empty()) << before.journal_error;

  auto reopened = Session::reopen(file);
  ASSERT_TRUE(reopened) << reopened.error().message;
  ASSERT_TRUE(reopened->recording().has_value());
  const RecordingBase& got = *reopened->recording();
  EXPECT_EQ(got.label, base.label);
  EXPECT_EQ(got.hours, base.hours);
  ASSERT_EQ(got.bouts.size(), base.bouts.size());
  for (std::size_t k = 0; k < base.bouts.size(); ++k)
    expectSameObservation(got.bouts[k], base.bouts[k]);
  EXPECT_EQ(got.top_up_targets, base.top_up_targets);
  EXPECT_EQ(got.d_efficiency, base.d_efficiency);
  EXPECT_TRUE(got.has_temperature);
  EXPECT_EQ(got.k_g_per_c, base.k_g_per_c);
  EXPECT_EQ(got.k_stderr_g_per_c, base.k_stderr_g_per_c);
  EXPECT_EQ(got.reference_c, base.reference_c);
  expectSameMetrics(before, reopened->snapshot());

  // Forgetting it is journaled too: the next reopen fits the desk poses alone.
  reopened->forgetRecording();
  const SessionSnapshot desk_only = reopened->snapshot();
  EXPECT_FALSE(desk_only.fit.has_value());  // five desk poses alone identify no fit
  auto again = Session::reopen(file);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_FALSE(again->recording().has_value());
  expectSameMetrics(desk_only, again->snapshot());

  // A journal started after the base (the app's first capture) writes the base first.
  Session late(simulatedIdentity(sensor));
  late.startFromRecording(base);
  const std::string late_file = path("late.jsonl");
  ASSERT_TRUE(late.startJournal(late_file));
  auto late_reopened = Session::reopen(late_file);
  ASSERT_TRUE(late_reopened) << late_reopened.error().message;
  ASSERT_TRUE(late_reopened->recording().has_value());
  EXPECT_EQ(late_reopened->recording()->bouts.size(), 8u);
}

TEST_F(JournalTest, ADamagedBaseLineIsNamedAndOnlyThatLineIsLost) {
  const auto sensor = SimulatedSensor::adxl345(36);
  Session session(simulatedIdentity(sensor));
  const std::string file = path("bad-base.jsonl");
  ASSERT_TRUE(session.startJournal(file));
  std::mt19937_64 rng(37);
  Observation o = simulatedPose(sensor, icosahedronTargets()[2], 200, 100.0, rng);
  o.target = 2;
  ASSERT_TRUE(session.addObservation(o));
  {
    std::ofstream out(file, std::ios::app);
    out << R"({"op":"base","base":{"label":"x","bouts":[]}})"
        << "\n";
    out << R"({"op":"base","base":{"label":"x","bouts":[{"mean":[0,0,1]}]}})"
        << "\n";
  }
  auto contents = Journal::read(file);
  ASSERT_TRUE(contents) << contents.error().message;
  EXPECT_EQ(contents->damaged_lines, 2u);
  EXPECT_NE(contents->first_damage.find("base: field 'bouts'"), std::string::npos)
      << contents->first_damage;
  EXPECT_EQ(contents->entries.size(), 1u);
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

std::string slurp(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Replaces line `number` (1 = the header) of a file.
void replaceLine(const std::string& file, std::size_t number, const std::string& with) {
  std::istringstream in(slurp(file));
  std::string out, line;
  for (std::size_t n = 1; std::getline(in, line); ++n) out += (n == number ? with : line) + "\n";
  std::ofstream(file, std::ios::binary | std::ios::trunc) << out;
}

Observation poseAt(int target, double x) {
  Observation o;
  o.mean = Vec3(x, 0.25, 0.5);
  o.covariance = Mat3::Identity() * 1e-8;
  o.samples = 50;
  o.t_start = x;
  o.t_end = x + 2.0;
  o.target = target;
  return o;
}

TEST_F(JournalTest, ADamagedMiddleLineLosesOnlyThatLine) {
  const std::string file = path("damaged.jsonl");
  {
    Session session;
    ASSERT_TRUE(session.startJournal(file));
    for (int k = 0; k < 4; ++k) ASSERT_TRUE(session.addObservation(poseAt(k, 0.1 * k)));
  }
  replaceLine(file, 3, "{\"op\":\"capture\",\"observation\":{\"mean\":[0.1,0.2");  // cut
  const std::string damaged = slurp(file);

  auto read = Journal::read(file);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(read->entries.size(), 3u);
  EXPECT_EQ(read->damaged_lines, 1u);
  EXPECT_EQ(read->first_damaged_line, 3u);

  auto r = Session::reopen(file);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->observations().size(), 3u);  // the poses before and after the damaged line
  EXPECT_EQ(r->observations()[0].target, 0);
  EXPECT_EQ(r->observations()[1].target, 2);
  EXPECT_EQ(r->observations()[2].target, 3);
  const std::string& note = r->recoveryNote();
  EXPECT_NE(note.find("1 damaged line skipped"), std::string::npos) << note;
  EXPECT_NE(note.find("line 3"), std::string::npos) << note;
  EXPECT_NE(note.find(file + ".damaged-1"), std::string::npos) << note;
  // The original is kept byte for byte; the session file now reads clean and takes appends.
  EXPECT_EQ(slurp(file + ".damaged-1"), damaged);
  ASSERT_TRUE(r->addObservation(poseAt(5, 0.9)));
  auto again = Journal::read(file);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->damaged_lines, 0u);
  EXPECT_EQ(again->entries.size(), 4u);
  auto reopened = Session::reopen(file);
  ASSERT_TRUE(reopened);
  EXPECT_EQ(reopened->observations().size(), 4u);
  EXPECT_TRUE(reopened->recoveryNote().empty());
}

TEST_F(JournalTest, AnOutOfRangeFieldInALineIsNamedAndOnlyThatLineIsLost) {
  const std::string file = path("range.jsonl");
  {
    Session session;
    ASSERT_TRUE(session.startJournal(file));
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(session.addObservation(poseAt(k, 0.1 * k)));
  }
  // 2^32 + 3: get<int>() would wrap it to 3, a valid target.
  std::string line = toJson(poseAt(1, 0.1)).dump();
  line.replace(line.find("\"target\":1"), 10, "\"target\":4294967299");
  replaceLine(file, 3, "{\"op\":\"capture\",\"observation\":" + line + "}");
  auto read = Journal::read(file);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(read->entries.size(), 2u);
  EXPECT_EQ(read->damaged_lines, 1u);
  EXPECT_NE(read->first_damage.find("field 'target'"), std::string::npos) << read->first_damage;
  EXPECT_NE(read->first_damage.find("4294967299"), std::string::npos) << read->first_damage;
}

TEST_F(JournalTest, AHugeFileIsRefusedUnreadAndUnchanged) {
  const std::string file = path("huge.jsonl");
  {
    Session session;
    ASSERT_TRUE(session.startJournal(file));
  }
  {
    std::ofstream out(file, std::ios::app | std::ios::binary);
    const std::string undo = "{\"op\":\"undo\"}\n";
    std::string block;
    while (block.size() < (1u << 20)) block += undo;
    for (std::size_t written = 0; written <= kMaxJournalBytes; written += block.size())
      out << block;
  }
  const auto size = fs::file_size(file);
  auto r = Session::reopen(file);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("larger than 16 MiB"), std::string::npos) << r.error().message;
  EXPECT_EQ(fs::file_size(file), size);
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
  ASSERT_TRUE(r) << r.error().message;  // the garbage line is skipped, the undo after it kept
  EXPECT_EQ(r->observations().size(), 0u);
  EXPECT_NE(r->recoveryNote().find("line 3: not a JSON object"), std::string::npos)
      << r->recoveryNote();
  // A damaged header cannot be recovered: refused, naming the field.
  const std::string bad_header = path("bad-header.jsonl");
  {
    Session s2;
    ASSERT_TRUE(s2.startJournal(bad_header));
  }
  std::string header = slurp(bad_header);
  header.replace(header.find("\"fallback_sigma_g\":0.004"), 24, "\"fallback_sigma_g\":0");
  std::ofstream(bad_header, std::ios::trunc) << header;
  auto h = Session::reopen(bad_header);
  ASSERT_FALSE(h);
  EXPECT_NE(h.error().message.find("line 1 (the header): field 'settings.fit.fallback_sigma_g' "
                                   "must be greater than 0 and at most 1 (got 0)"),
            std::string::npos)
      << h.error().message;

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
  options.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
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
