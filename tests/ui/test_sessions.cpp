// Sessions a person can find again (issue 14 item 3): New session sets the current one aside,
// Recent sessions lists it, Open session continues it; the app asks before setting a session
// aside; an unreadable journal changes nothing. Also the desktop file dialog's command line and
// answer (with a stand-in `zenity` on PATH), and library errors said in plain words.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "ui/control/capture_controller.hpp"
#include "ui/control/plain_errors.hpp"
#include "ui/control/session_keeper.hpp"
#include "ui/desktop/file_dialog.hpp"

namespace icocal::ui {
namespace {

std::filesystem::path tempDir(const char* name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("icocal_sessions_" + std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

Observation poseAt(int target) {
  Observation o;
  o.mean = icosahedronTargets()[static_cast<std::size_t>(target)];
  o.covariance = Mat3::Identity() * 1e-8;
  o.samples = 200;
  o.t_end = 2.0;
  o.target = target;
  return o;
}

TEST(Sessions, NewSessionSetsTheOldOneAsideAndOpenSessionContinuesIt) {
  const auto dir = tempDir("new_open");
  const std::string journal = (dir / "session.jsonl").string();
  AppState state;
  SessionKeeper keeper(journal);
  keeper.start(state);
  ASSERT_TRUE(keeper.session().addObservation(poseAt(0)));
  ASSERT_TRUE(keeper.session().addObservation(poseAt(5)));
  EXPECT_TRUE(keeper.recentSessions().empty());

  keeper.newSession(state);
  EXPECT_TRUE(keeper.session().observations().empty());
  EXPECT_NE(state.notice.find("2 poses are kept in"), std::string::npos) << state.notice;
  const auto recent = keeper.recentSessions();
  ASSERT_EQ(recent.size(), 1u);
  EXPECT_NE(recent[0].label.find("2 poses"), std::string::npos) << recent[0].label;
  EXPECT_TRUE(std::filesystem::exists(recent[0].path));
  EXPECT_TRUE(std::filesystem::exists(journal));  // the new session journals too

  // One pose in the new session, then open the old one: the new one is set aside in turn.
  ASSERT_TRUE(keeper.session().addObservation(poseAt(3)));
  ASSERT_TRUE(keeper.openSession(recent[0].path, state));
  ASSERT_EQ(keeper.session().observations().size(), 2u);
  EXPECT_EQ(keeper.session().observations()[1].target, 5);
  const auto after = keeper.recentSessions();
  ASSERT_EQ(after.size(), 1u);  // the one opened is live again, the other one is listed
  EXPECT_NE(after[0].label.find("1 pose"), std::string::npos) << after[0].label;
  // It goes on journaling where it was: a restart reopens both poses.
  ASSERT_TRUE(keeper.session().addObservation(poseAt(7)));
  SessionKeeper again(journal);
  again.start(state);
  EXPECT_EQ(again.session().observations().size(), 3u);
  std::filesystem::remove_all(dir);
}

TEST(Sessions, ARestartReopensTheRecordingTheSessionStartedFrom) {
  // File → Start from a recording, then the app is killed: the restart fits on the recording's
  // bouts again and the Results panel says so; New session forgets them.
  const auto dir = tempDir("base");
  const std::string journal = (dir / "session.jsonl").string();
  RecordingBase base;
  base.label = "knee.cwa";
  base.hours = 71.2;
  for (int t : {0, 2, 4, 6, 8, 10}) base.bouts.push_back(poseAt(t));
  for (Observation& o : base.bouts) o.target = kFreePose;
  base.top_up_targets = {1, 3};
  base.d_efficiency = 0.83;
  {
    AppState state;
    SessionKeeper keeper(journal);
    keeper.start(state);
    keeper.session().startFromRecording(base);
    ASSERT_TRUE(keeper.session().addObservation(poseAt(1)));
  }
  AppState state;
  SessionKeeper keeper(journal);
  keeper.start(state);
  ASSERT_TRUE(keeper.session().recording().has_value());
  EXPECT_EQ(keeper.session().recording()->bouts.size(), 6u);
  EXPECT_EQ(keeper.session().observations().size(), 1u);
  EXPECT_NE(state.notice.find("1 captured pose and the 6 still bouts of knee.cwa"),
            std::string::npos)
      << state.notice;
  EXPECT_EQ(state.recording.summary,
            "knee.cwa: 6 still bouts over 71.2 h, D-efficiency 83 %; desk top-up: targets 2, 4");
  keeper.newSession(state);
  EXPECT_FALSE(keeper.session().recording().has_value());
  EXPECT_TRUE(state.recording.summary.empty()) << state.recording.summary;
}

TEST(Sessions, AnUnreadableJournalIsRefusedAndNothingChanges) {
  const auto dir = tempDir("unreadable");
  AppState state;
  SessionKeeper keeper((dir / "session.jsonl").string());
  keeper.start(state);
  ASSERT_TRUE(keeper.session().addObservation(poseAt(2)));
  std::ofstream(dir / "broken.jsonl") << "{not json\n";
  const Status st = keeper.openSession((dir / "broken.jsonl").string(), state);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("Cannot open the session"), std::string::npos);
  EXPECT_EQ(keeper.session().observations().size(), 1u);
  EXPECT_TRUE(keeper.recentSessions().empty());  // nothing was set aside
  std::filesystem::remove_all(dir);
}

TEST(Sessions, TheAppAsksBeforeSettingASessionAside) {
  const auto dir = tempDir("ask");
  AppOptions o;
  o.journal = (dir / "session.jsonl").string();
  o.source = "none";
  o.config_dir = dir.string();
  AppState state;
  CaptureController c(o, state);
  ASSERT_TRUE(c.start(state));
  ASSERT_TRUE(c.session().addObservation(poseAt(1)));
  state.request(Action::kNewSession);
  c.apply(state);
  ASSERT_TRUE(state.confirm.has_value());  // asked, not done
  EXPECT_NE(state.confirm->question.find("1 pose"), std::string::npos);
  EXPECT_EQ(c.session().observations().size(), 1u);
  state.requests.push_back(state.confirm->on_yes);  // "New session"
  state.confirm.reset();
  c.apply(state);
  EXPECT_TRUE(c.session().observations().empty());
  state.request(Action::kListSessions);
  c.apply(state);
  EXPECT_EQ(state.recent_sessions.size(), 1u);
  // Space with no sensor says to connect one, not to hold still.
  state.request(Action::kCapture);
  c.apply(state);
  EXPECT_NE(state.notice.find("Connect one"), std::string::npos) << state.notice;
  std::filesystem::remove_all(dir);
}

TEST(Sessions, AskingToConnectAnotherSensorKeepsTheSessionsOwnStreaming) {
  // A session of sim:1 with a pose; the user types sim:2 (another serial): the app asks
  // before setting the session aside, and meanwhile sim:1 streams as before.
  const auto dir = tempDir("another");
  AppOptions o;
  o.journal = (dir / "session.jsonl").string();
  o.source = "sim:1";
  o.config_dir = dir.string();
  AppState state;
  CaptureController c(o, state);
  ASSERT_TRUE(c.start(state));
  ASSERT_EQ(state.device.spec, "sim:1");
  ASSERT_TRUE(c.session().addObservation(poseAt(1)));
  state.request(Action::kConnect, "sim:2");
  c.apply(state);
  ASSERT_TRUE(state.confirm.has_value());
  EXPECT_NE(state.confirm->question.find("is not the sensor of the current session"),
            std::string::npos)
      << state.confirm->question;
  EXPECT_TRUE(state.device.connected);
  EXPECT_EQ(state.device.spec, "sim:1");
  EXPECT_EQ(c.session().observations().size(), 1u);
  state.requests.push_back(state.confirm->on_yes);  // "Connect and set the session aside"
  state.confirm.reset();
  c.apply(state);
  EXPECT_EQ(state.device.spec, "sim:2");
  EXPECT_TRUE(c.session().observations().empty());
  std::filesystem::remove_all(dir);
}

TEST(FileDialog, ZenityAndKdialogCommandLines) {
  DialogRequest r;
  r.kind = DialogKind::kSave;
  r.title = "Save";
  r.initial_path = "/home/u/Documents/icocal/a.icocal.json";
  r.filter_name = "Calibration files";
  r.filter_glob = "*.icocal.json";
  const auto z = dialogCommand("zenity", r);
  EXPECT_NE(std::find(z.begin(), z.end(), "--save"), z.end());
  EXPECT_NE(std::find(z.begin(), z.end(), "--filename=" + r.initial_path), z.end());
  const auto k = dialogCommand("kdialog", r);
  EXPECT_EQ(k[1], "--getsavefilename");
  EXPECT_EQ(k[2], r.initial_path);
}

TEST(FileDialog, TheDialogsAnswerComesBackAndNoneMeansTypedPath) {
  const auto dir = tempDir("dialog");
  // A stand-in zenity: prints the path it was offered with "-chosen" appended.
  const auto fake = dir / "zenity";
  std::ofstream(fake) << "#!/bin/sh\nfor a in \"$@\"; do case \"$a\" in --filename=*) echo "
                         "\"${a#--filename=}-chosen\";; esac; done\n";
  std::filesystem::permissions(fake, std::filesystem::perms::owner_all);
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", (dir.string() + ":" + old_path).c_str(), 1);
  setenv("ICOCAL_FILE_DIALOG", "zenity", 1);
  EXPECT_EQ(desktopFileDialog(), "zenity");
  FileDialog d;
  DialogRequest r;
  r.initial_path = "/tmp/x.icocal.json";
  ASSERT_TRUE(d.start(r));
  std::optional<Result<std::string>> answer;
  for (int i = 0; i < 500 && !answer; ++i) {
    answer = d.poll();
    if (!answer) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(answer.has_value());
  ASSERT_TRUE(*answer) << answer->error().message;
  EXPECT_EQ(**answer, "/tmp/x.icocal.json-chosen");
  setenv("ICOCAL_FILE_DIALOG", "none", 1);
  EXPECT_EQ(desktopFileDialog(), "");
  EXPECT_FALSE(FileDialog().start(r));  // the caller asks for a typed path
  setenv("PATH", old_path.c_str(), 1);
  unsetenv("ICOCAL_FILE_DIALOG");
  std::filesystem::remove_all(dir);
}

TEST(FileDialog, TheDefaultExportFolderIsTheDocumentsFolder) {
  const auto dir = tempDir("documents");
  std::filesystem::create_directories(dir / "Documents");
  const std::string old_home = std::getenv("HOME") ? std::getenv("HOME") : "";
  setenv("HOME", dir.string().c_str(), 1);
  unsetenv("ICOCAL_EXPORT_DIR");
  unsetenv("XDG_CONFIG_HOME");
  EXPECT_EQ(defaultExportDirectory(), (dir / "Documents" / "icocal").string());
  setenv("ICOCAL_EXPORT_DIR", "/srv/cal", 1);
  EXPECT_EQ(defaultExportDirectory(), "/srv/cal");
  unsetenv("ICOCAL_EXPORT_DIR");
  setenv("HOME", old_home.c_str(), 1);
  std::filesystem::remove_all(dir);
}

TEST(PlainErrors, LibraryMessagesInPlainWords) {
  const std::string json =
      "x.icocal.json is not valid JSON: [json.exception.parse_error.101] parse error at line 1";
  EXPECT_EQ(plainError(json).find("[json"), std::string::npos);
  EXPECT_NE(plainError(json).find("not a calibration file"), std::string::npos);
  EXPECT_NE(plainError("cannot open calibration file /a/b: No such file or directory")
                .find("no file at that path"),
            std::string::npos);
  EXPECT_NE(plainError("x: field 'S' is not positive definite").find("damaged"), std::string::npos);
  EXPECT_EQ(plainError("Something new"), "Something new");
}

}  // namespace
}  // namespace icocal::ui
