// How the capture controller carries out the requests the panels and shortcuts make, one
// function per concern: the session's poses, the view, the sources, the sessions, the files and
// the device, the recording the session starts from. Each says whether the action was its own.
#include <filesystem>

#include "ui/control/capture_controller.hpp"
#include "ui/control/plain_errors.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include "device/source.hpp"
#endif

namespace icocal::ui {

namespace {

// The outcome of a request as a notice: the error, or what was done.
void sayOutcome(const Status& st, const std::string& done, AppState& state) {
  if (!st)
    state.say(st.error().message, 10.0);
  else if (!done.empty())
    state.say(done, 4.0);
}

bool streamingNow(const AppState& state) {
  return state.device.connected && state.device.status != "ended" &&
         state.device.status != "disconnected" && state.device.status != "failed";
}

}  // namespace

void CaptureController::carryOut(const Request& r, AppState& state) {
  carryOutPoses(r, state) || carryOutView(r, state) || carryOutSource(r, state) ||
      carryOutSessions(r, state) || carryOutFiles(r, state) || carryOutRecordingBase(r, state);
}

bool CaptureController::carryOutPoses(const Request& r, AppState& state) {
  Session& s = session();
  switch (r.action) {
    case Action::kCapture: {
      if (!streamingNow(state)) {
        state.say("Not captured: no sensor is streaming. Connect one in the Device panel.", 8.0);
        return true;
      }
      auto captured = s.captureNow();
      if (!captured) {
        state.say("Not captured: " + captured.error().message, 8.0);
      } else {
        const int target = s.observations()[*captured].target;
        state.say(target >= 0 ? "Captured target " + std::to_string(target + 1)
                              : std::string("Captured a free pose"),
                  4.0);
      }
      return true;
    }
    case Action::kCaptureFree: {
      if (!streamingNow(state)) {
        state.say("Not captured: no sensor is streaming. Connect one in the Device panel.", 8.0);
        return true;
      }
      auto captured = s.captureFree();
      state.say(captured ? std::string("Captured a free pose (not a target: it adds to the fit, "
                                       "no target is ticked)")
                         : "Not captured: " + captured.error().message,
                captured ? 6.0 : 8.0);
      return true;
    }
    case Action::kUndo:
      sayOutcome(s.undo(), "Removed the last pose (turn the sensor before it is captured again)",
                 state);
      return true;
    case Action::kRetake:
      sayOutcome(s.retake(r.index),
                 "Target " + std::to_string(r.index + 1) + " removed: hold it again to retake it",
                 state);
      return true;
    case Action::kClear:
      sayOutcome(s.clear(), "All poses removed", state);
      return true;
    case Action::kToggleAutoCapture:
    case Action::kSetAutoCapture: {
      const bool on =
          r.action == Action::kSetAutoCapture ? r.index != 0 : !state.settings.auto_capture;
      state.settings.auto_capture = on;
      s.setMode(on ? CaptureMode::kAuto : CaptureMode::kManual);
      state.say(on ? "Auto-capture on" : "Auto-capture off: press Space to capture", 4.0);
      return true;
    }
    default:
      return false;
  }
}

bool CaptureController::carryOutView(const Request& r, AppState& state) {
  switch (r.action) {
    case Action::kResetView:
      state.settings.camera.reset();
      return true;
    case Action::kToggleHelp:
      state.show_help = !state.show_help;
      return true;
    case Action::kQuit:
      state.quit = true;
      return true;
    case Action::kFinishGuide:
      state.show_guide = false;
      state.settings.first_run_guide_done = true;
      return true;
    default:
      return false;
  }
}

void CaptureController::connectRequested(const Request& r, AppState& state) {
  if (options_.demo_tour) {
    state.say("The demo tour is running: restart without --demo-tour to use a device", 8.0);
    return;
  }
  const Status st = connect(r.text, state, r.index == 1);
  if (st) {
    state.connect_error.clear();
    return;
  }
  refreshSources(state);
  state.connect_error = connectError(r.text, st.error().message, state.sources);
  if (link_.connected())  // a spec that fails changes nothing
    state.connect_error += "\nStill connected to " + state.device.spec + ".";
  state.say("Could not connect to " + r.text + ": see the Device panel", 8.0);
}

bool CaptureController::carryOutSource(const Request& r, AppState& state) {
  SimulatorControl* sim = nullptr;
#ifdef ICOCAL_UI_WITH_DEVICES
  sim = link_.simulator();
#endif
  switch (r.action) {
    case Action::kConnect:
      connectRequested(r, state);
      return true;
    case Action::kDisconnect:
      link_.disconnect(state);
      return true;
    case Action::kRestartTour:
      if (sim) hand_.playTour(*sim, state);
      return true;
    case Action::kHoldSensor:
      if (sim) hand_.hold(*sim, state);
      return true;
    case Action::kStartRecording:
      sayOutcome(link_.startRecording(r.text, state), "Recording to " + r.text, state);
      return true;
    case Action::kStopRecording:
      if (auto st = link_.stopRecording(state); !st) state.say(st.error().message, 10.0);
      return true;
    default:
      return false;
  }
}

void CaptureController::openSession(const Request& r, AppState& state) {
  if (r.index != 1 &&
      askBeforeSettingAside("Open another session?",
                            "Open " + std::filesystem::path(r.text).filename().string(),
                            Request{Action::kOpenSession, r.text, 1}, "is first", state))
    return;
  if (auto st = keeper_.openSession(r.text, state); !st) {
    state.say(st.error().message, 12.0);
    return;
  }
  if (link_.connected() && keeper_.wouldSetAside(link_.identity())) {
    const std::string other = link_.identity().name;
    link_.disconnect(state);
    state.say("Opened the session of " + session().device().name +
                  ": connect that sensor "
                  "to continue it (" +
                  other + " was disconnected)",
              12.0);
  }
  state.recent_sessions = keeper_.recentSessions();
}

bool CaptureController::carryOutSessions(const Request& r, AppState& state) {
  switch (r.action) {
    case Action::kNewSession:
      if (r.index != 1 && askBeforeSettingAside("Start a new session?", "New session",
                                                Request{Action::kNewSession, {}, 1}, "is", state))
        return true;
      keeper_.newSession(state);
      return true;
    case Action::kOpenSession:
      openSession(r, state);
      return true;
    case Action::kListSessions:
      state.recent_sessions = keeper_.recentSessions();
      return true;
    default:
      return false;
  }
}

bool CaptureController::carryOutFiles(const Request& r, AppState& state) {
  if (files_.browse(r, keeper_.journalPath(), state)) return true;
  switch (r.action) {
    case Action::kSaveCalibration: {  // Ctrl+S: what the Export panel shows
      const std::string path = !state.export_path.empty()
                                   ? state.export_path
                                   : state.export_directory + "/" + state.default_export_stem +
                                         kCalibrationFileExtension;
      saveSession(session(), path,
                  state.export_path.empty() ? ExportFormat::kCalibrationFile : state.export_format,
                  state);
      return true;
    }
    case Action::kExport:
      saveSession(session(), r.text, static_cast<ExportFormat>(r.index), state);
      return true;
    case Action::kLoadCalibration:
      verifyCalibration(r.text, state);
      return true;
    case Action::kUnloadCalibration:
      state.loaded.reset();
      return true;
    case Action::kOpenFolder:
      if (auto st = openFolder(r.text); !st) state.say(st.error().message, 8.0);
      return true;
    case Action::kWriteToDevice:
      device_write_.request(r, session(), link_, state);
      return true;
    default:
      return false;
  }
}

bool CaptureController::carryOutRecordingBase(const Request& r, AppState& state) {
  switch (r.action) {
    case Action::kStartFromRecording:
      if (auto st = recording_.start(r.text); !st) {
        state.say(st.error().message, 8.0);
      } else {
        state.recording = RecordingView{};
        state.recording.running = true;
        state.recording.reading = std::filesystem::path(r.text).filename().string();
      }
      return true;
    case Action::kCancelRecording:
      recording_.cancel();
      return true;
    case Action::kForgetRecording:
      session().forgetRecording();
      state.recording = RecordingView{};
      return true;
    default:
      return false;
  }
}

bool CaptureController::askBeforeSettingAside(const std::string& title, const std::string& yes,
                                              const Request& then, const char* verb,
                                              AppState& state) {
  const std::size_t n = session().observations().size();
  if (n == 0) return false;
  state.confirm = Confirmation{title,
                               "The current session (" + std::to_string(n) + " pose" +
                                   (n == 1 ? "" : "s") + ") " + verb +
                                   " set aside: it is kept and File \xe2\x86\x92 Recent "
                                   "sessions opens it again.",
                               yes, then};
  return true;
}

}  // namespace icocal::ui
