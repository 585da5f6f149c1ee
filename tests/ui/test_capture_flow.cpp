// The capture flow without a window: the CaptureController driven by the demo tour, with
// requests as the panels and shortcuts make them.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/files/calibration_file.hpp"
#include "ui/control/capture_controller.hpp"

namespace icocal::ui {
namespace {

std::filesystem::path tempDir(const char* name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("icocal_flow_" + std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

AppOptions demoOptions() {
  AppOptions o;
  o.demo_tour = true;
  o.ephemeral = true;
  o.demo_samples_per_frame = 50;
  return o;
}

/// Runs frames (update + apply) until the demo ends or `frames` have run.
void runFrames(CaptureController& c, AppState& s, int frames) {
  for (int i = 0; i < frames && !c.demoFinished(); ++i) {
    c.update(s);
    c.apply(s);
  }
}

int capturedCount(const AppState& s) {
  int n = 0;
  for (bool b : s.snapshot.target_captured) n += b ? 1 : 0;
  return n;
}

TEST(CaptureFlow, TheDemoTourCapturesAllTwelveTargetsAndFits) {
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  EXPECT_TRUE(c.streaming());
  runFrames(c, s, 1000);
  ASSERT_TRUE(c.demoFinished());
  EXPECT_FALSE(c.streaming());
  EXPECT_EQ(capturedCount(s), 12);
  ASSERT_TRUE(s.snapshot.fit.has_value());
  EXPECT_TRUE(s.snapshot.verdict.good_enough);
  for (TargetState t : s.sphere.targets) EXPECT_EQ(t, TargetState::kCaptured);
  EXPECT_EQ(s.sphere.observations.size(), 12u);
  EXPECT_FALSE(s.sphere.next_target.has_value());
  ASSERT_TRUE(s.sphere.live.has_value());
  EXPECT_NEAR(s.sphere.live->norm(), 1.0, 1e-9);
  // The heat map after the full icosahedron is (nearly) uniform at d = 9.
  const HeatMap& h = s.heatMap();
  ASSERT_EQ(h.mode, HeatMap::Mode::kPredictionVariance);
  for (const Vec3& x : {Vec3(1, 2, 3), Vec3(-1, 0, 0.2), Vec3(0, 0, -1)})
    EXPECT_LT(h.normalised(h.valueAt(x)), 0.1f);
}

TEST(CaptureFlow, BeforeNinePosesCoverageAndANextTarget) {
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  while (capturedCount(s) < 4 && !c.demoFinished()) runFrames(c, s, 1);
  ASSERT_EQ(capturedCount(s), 4);
  EXPECT_FALSE(s.snapshot.fit.has_value());
  EXPECT_EQ(s.heatMap().mode, HeatMap::Mode::kCoverage);
  ASSERT_TRUE(s.sphere.next_target.has_value());
  EXPECT_EQ(s.sphere.targets[*s.sphere.next_target], TargetState::kNext);
  int pending = 0;
  for (TargetState t : s.sphere.targets) pending += t == TargetState::kPending ? 1 : 0;
  EXPECT_EQ(pending, 7);
}

TEST(CaptureFlow, UndoRetakeClearAndAutoCaptureRequests) {
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  runFrames(c, s, 1000);
  ASSERT_EQ(s.snapshot.poses.size(), 12u);
  const int last_target = s.snapshot.poses.back().observation.target;
  const std::uint64_t design_before = s.design_revision;

  s.request(Action::kUndo);
  c.apply(s);
  EXPECT_EQ(s.snapshot.poses.size(), 11u);
  EXPECT_FALSE(s.snapshot.target_captured[last_target]);
  EXPECT_EQ(s.sphere.targets[last_target], TargetState::kNext);
  EXPECT_NE(s.design_revision, design_before);
  EXPECT_GT(s.heatMap().valueAt(icosahedronTargets()[last_target]), 15.0);  // the gap shows

  s.request(Action::kRetake, {}, 2);
  c.apply(s);
  EXPECT_EQ(s.snapshot.poses.size(), 10u);
  EXPECT_FALSE(s.snapshot.target_captured[2]);

  s.request(Action::kSetAutoCapture, {}, 0);
  c.apply(s);
  EXPECT_FALSE(s.settings.auto_capture);
  EXPECT_EQ(c.session().snapshot().mode, CaptureMode::kManual);
  s.request(Action::kToggleAutoCapture);
  c.apply(s);
  EXPECT_TRUE(s.settings.auto_capture);

  s.request(Action::kClear);
  c.apply(s);
  EXPECT_TRUE(s.snapshot.poses.empty());
  EXPECT_EQ(s.heatMap().mode, HeatMap::Mode::kNone);

  s.request(Action::kUndo);  // nothing left to undo: a message, no crash
  c.apply(s);
  EXPECT_FALSE(s.notice.empty());
}

// Issue 22: free poses only by their own key. Space captures at a target; F a free pose.
TEST(CaptureFlow, FCapturesAFreePoseAndSpaceOnlyAtATarget) {
  AppState s;
  s.settings.auto_capture = false;
  AppOptions o = demoOptions();
  CaptureController c(o, s);
  ASSERT_TRUE(c.start(s).ok());
  s.request(Action::kSetAutoCapture, {}, 0);
  c.apply(s);
  // Before the first still hold a capture is refused with the reason.
  s.request(Action::kCaptureFree);
  c.apply(s);
  EXPECT_TRUE(s.snapshot.poses.empty());
  EXPECT_NE(s.notice.find("Not captured"), std::string::npos);
  // Wait for a still run, then capture it by hand as a free pose.
  for (int i = 0; i < 200 && s.snapshot.stillness.state != StillState::kStill; ++i)
    runFrames(c, s, 1);
  ASSERT_EQ(s.snapshot.stillness.state, StillState::kStill);
  EXPECT_TRUE(s.snapshot.poses.empty());  // manual mode: nothing captured by itself
  s.request(Action::kCaptureFree);
  c.apply(s);
  ASSERT_EQ(s.snapshot.poses.size(), 1u);
  EXPECT_EQ(s.snapshot.poses[0].observation.target, kFreePose);
  EXPECT_NE(s.notice.find("free pose"), std::string::npos) << s.notice;
  // The same hold again, by Space: refused (it is captured already).
  s.request(Action::kCapture);
  c.apply(s);
  EXPECT_EQ(s.snapshot.poses.size(), 1u);
  EXPECT_NE(s.notice.find("already captured"), std::string::npos) << s.notice;
}

TEST(CaptureFlow, ExportsTheCalibrationFileAndTheCHeaderAndLoadsItBack) {
  const auto dir = tempDir("export");
  AppState s;
  CaptureController c(demoOptions(), s);
  ASSERT_TRUE(c.start(s).ok());
  // Nothing to save before the fit: a message, no file.
  const std::string early = (dir / "early.icocal.json").string();
  s.request(Action::kExport, early, static_cast<int>(ExportFormat::kCalibrationFile));
  c.apply(s);
  EXPECT_FALSE(std::filesystem::exists(early));
  EXPECT_FALSE(s.export_ok);

  runFrames(c, s, 1000);
  ASSERT_TRUE(s.snapshot.fit.has_value());
  const std::string json = (dir / (s.default_export_stem + ".icocal.json")).string();
  const std::string header = (dir / "cal.h").string();
  s.request(Action::kExport, json, static_cast<int>(ExportFormat::kCalibrationFile));
  s.request(Action::kExport, header, static_cast<int>(ExportFormat::kCHeader));
  c.apply(s);
  EXPECT_TRUE(s.export_ok) << s.export_message;
  const auto file = readCalibrationFile(json);
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->observations.size(), 12u);
  EXPECT_NEAR((file->calibration().S - s.snapshot.fit->calibration.S).norm(), 0.0, 1e-12);
  std::ifstream in(header);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("ICOCAL_S"), std::string::npos);

  // Load it and read the live calibrated |a|: the tour ends held still, so about 1 g.
  s.request(Action::kLoadCalibration, json);
  c.apply(s);
  ASSERT_TRUE(s.loaded.has_value());
  c.update(s);
  EXPECT_NEAR(s.loaded->live_norm_g, 1.0, 0.01);
  EXPECT_GT(std::abs(s.loaded->live_uncalibrated_g - 1.0), std::abs(s.loaded->live_norm_g - 1.0));

  // A corrupt file is refused with a message; nothing stays loaded.
  std::ofstream(dir / "bad.icocal.json") << "{\"format\": \"icocal-calibration\"";
  s.request(Action::kLoadCalibration, (dir / "bad.icocal.json").string());
  c.apply(s);
  EXPECT_FALSE(s.loaded.has_value());
  EXPECT_FALSE(s.notice.empty());
  std::filesystem::remove_all(dir);
}

TEST(CaptureFlow, TheJournalReopensWhereTheSessionStopped) {
  const auto dir = tempDir("journal");
  const std::string journal = (dir / "session.jsonl").string();
  std::size_t poses_before = 0;
  {
    AppOptions o = demoOptions();
    o.journal = journal;
    AppState s;
    CaptureController c(o, s);
    ASSERT_TRUE(c.start(s).ok());
    while (s.snapshot.poses.size() < 5 && !c.demoFinished()) runFrames(c, s, 1);
    poses_before = s.snapshot.poses.size();
    ASSERT_EQ(poses_before, 5u);
  }  // the app goes away (as after a crash: every capture is already on disk)
  AppOptions o;
  o.journal = journal;
  o.source = "none";
  AppState s;
  CaptureController c(o, s);
  ASSERT_TRUE(c.start(s).ok());
  EXPECT_EQ(s.snapshot.poses.size(), poses_before);
  EXPECT_NE(s.notice.find("Reopened"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Issue 11 item 11: one damaged line in the middle used to refuse the whole journal, and the
// app set it aside as unreadable and started empty. Now it reopens with every intact pose,
// says what was lost, and keeps the original.
TEST(CaptureFlow, AJournalWithADamagedMiddleLineReopensWithTheOtherPoses) {
  const auto dir = tempDir("damagedjournal");
  const std::string journal = (dir / "session.jsonl").string();
  {
    AppOptions o = demoOptions();
    o.journal = journal;
    AppState s;
    CaptureController c(o, s);
    ASSERT_TRUE(c.start(s).ok());
    while (s.snapshot.poses.size() < 5 && !c.demoFinished()) runFrames(c, s, 1);
    ASSERT_EQ(s.snapshot.poses.size(), 5u);
  }
  // Cut the second capture line in half (as a crash in mid-write of a copy might).
  std::vector<std::string> lines;
  {
    std::ifstream in(journal);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
  }
  int captures = 0;
  for (std::string& line : lines) {
    if (line.find("\"op\":\"capture\"") == std::string::npos) continue;
    if (++captures == 2) line = line.substr(0, line.size() / 2);
  }
  ASSERT_EQ(captures, 5);
  {
    std::ofstream out(journal, std::ios::trunc);
    for (const std::string& line : lines) out << line << "\n";
  }
  AppOptions o;
  o.journal = journal;
  o.source = "none";
  AppState s;
  CaptureController c(o, s);
  ASSERT_TRUE(c.start(s).ok());
  EXPECT_EQ(s.snapshot.poses.size(), 4u) << s.notice;
  EXPECT_NE(s.notice.find("1 damaged line skipped"), std::string::npos) << s.notice;
  EXPECT_NE(s.notice.find("Reopened with 4 captured poses"), std::string::npos) << s.notice;
  EXPECT_TRUE(std::filesystem::exists(journal + ".damaged-1"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find("unreadable"), std::string::npos) << e.path();
  std::filesystem::remove_all(dir);
}

TEST(CaptureFlow, AnUnreadableJournalIsKeptAsideAndANewSessionStarts) {
  const auto dir = tempDir("badjournal");
  const std::string journal = (dir / "session.jsonl").string();
  std::ofstream(journal) << "this is not a session file\n";
  AppOptions o;
  o.journal = journal;
  o.source = "none";
  AppState s;
  CaptureController c(o, s);
  ASSERT_TRUE(c.start(s).ok());
  EXPECT_TRUE(s.snapshot.poses.empty());
  EXPECT_NE(s.notice.find("could not be read"), std::string::npos);
  int kept = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    kept += e.path().filename().string().find("unreadable") != std::string::npos ? 1 : 0;
  EXPECT_EQ(kept, 1);
  std::filesystem::remove_all(dir);
}

TEST(SphereModel, OutlierPosesMarkTheirTarget) {
  SessionSnapshot snap;
  PoseReport ok, bad;
  ok.observation.target = 0;
  ok.direction = icosahedronTargets()[0];
  bad.observation.target = 5;
  bad.direction = icosahedronTargets()[5] * 2.0;
  bad.outlier = true;
  snap.poses = {ok, bad};
  snap.target_captured[0] = snap.target_captured[5] = true;
  snap.next_target = 3;
  const SphereModel m = sphereModelFrom(snap, {});
  EXPECT_EQ(m.targets[0], TargetState::kCaptured);
  EXPECT_EQ(m.targets[5], TargetState::kOutlier);
  EXPECT_EQ(m.targets[3], TargetState::kNext);
  EXPECT_EQ(m.targets[1], TargetState::kPending);
  EXPECT_NEAR(m.observations[1].norm(), 1.0, 1e-12);
  EXPECT_FALSE(m.live.has_value());
}

}  // namespace
}  // namespace icocal::ui
