#include "ui/control/capture_controller.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "ui/desktop/settings.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include "device/axivity.hpp"
#include "device/source.hpp"
#endif

namespace icocal::ui {

namespace {

constexpr double kTrailSpanS = 1.5;      ///< the trail shows the last 1.5 s of motion
constexpr double kTrailSpacingS = 0.05;  ///< one trail point per 50 ms of stream time
constexpr std::size_t kRecentRawSamples = 32;

std::string journalPathFor(const AppOptions& o) {
  if (!o.journal.empty()) return o.journal;
  if (o.ephemeral || o.demo_tour) return "";
  return stateDirectory() + "/session.jsonl";
}

int demoSpeed(const AppOptions& o) {
  const bool headless = !o.screenshot_path.empty() || o.bench_frames > 0;
  return o.demo_samples_per_frame > 0 ? o.demo_samples_per_frame
         : headless                   ? DemoTour::kSamplesPerFrameHeadless
                                      : DemoTour::kSamplesPerFrameInteractive;
}

// A Connect that failed, in the panel's words: the reason without the advice to run
// `icocal devices` (the app lists them itself), then what can be opened now.
std::string connectError(const std::string& spec, std::string message,
                         const std::vector<SourceChoice>& sources) {
  for (std::size_t at; (at = message.find("`icocal devices`")) != std::string::npos;) {
    std::size_t from = at;
    for (const char* before : {"; ", "? ", ": "}) {
      const std::size_t b = message.rfind(before, at);
      if (b != std::string::npos && (from == at || b > from)) from = b;
    }
    if (from != at && message[from] == '?') ++from;  // keep the question mark
    const std::size_t to = message.find(';', at);
    message.erase(from, to == std::string::npos ? std::string::npos : to - from);
  }
  while (!message.empty() && (message.back() == ' ' || message.back() == ';' ||
                              message.back() == ',' || message.back() == ':'))
    message.pop_back();
  const std::string prefix = "cannot open " + spec + ": ";
  if (message.rfind(prefix, 0) == 0) message.erase(0, prefix.size());
  std::string text = "Could not connect to " + spec + ": " + message;
  if (!text.empty() && text.back() != '.' && text.back() != '?') text += '.';
  std::string usable;
  for (const SourceChoice& c : sources) {
    if (!c.note.empty()) continue;
    usable += "\n  " + c.label + " \xe2\x80\x94 " + c.spec;
  }
  text += usable.empty()
              ? "\nNothing else can be opened now: plug the sensor in and wait a few seconds."
              : "\nWhat can be opened now (pick it above, or type its spec):" + usable;
  return text;
}

}  // namespace

CaptureController::CaptureController(const AppOptions& options, AppState& state)
    : options_(options),
      keeper_(journalPathFor(options)),
      link_(options.profile, options.sim_pose_error_g, options.sim_noise_correlation_s) {
  state.demo_tour = options.demo_tour;
  buffer_.resize(8192);
}

CaptureController::~CaptureController() = default;

Status CaptureController::start(AppState& state) {
  keeper_.start(state);
  state.export_directory = state.settings.export_directory.empty()
                               ? defaultExportDirectory()
                               : state.settings.export_directory;
  state.settings.auto_capture = state.settings.auto_capture || options_.demo_tour;
  session().setMode(state.settings.auto_capture ? CaptureMode::kAuto : CaptureMode::kManual);

  if (options_.demo_tour) {
    demo_ = std::make_unique<DemoTour>(demoSpeed(options_), options_.sim_pose_error_g,
                                       options_.sim_noise_correlation_s);
    useDevice(demo_->identity(), state);
    state.device.connected = true;
    state.device.is_simulator = true;
    state.device.spec = "demo";
    state.device.name = "simulated ADXL345 (demo tour)";
    state.device.transport = "sim";
    state.device.status = "streaming";
    state.device.nominal_rate_hz = 100.0;
    refresh(state);
    return Ok{};
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  refreshSources(state);
  std::string spec = options_.source;
  if (spec.empty()) {
    for (const SourceChoice& c : state.sources)  // the first real device that can be used
      if (c.spec != "sim" && c.spec.rfind("sim:", 0) != 0 && c.note.empty()) {
        spec = c.spec;
        break;
      }
  }
  if (spec.empty()) spec = state.settings.last_source.empty() ? "sim" : state.settings.last_source;
  if (spec != "none") {
    if (auto st = connect(spec, state); !st) {
      state.say(st.error().message, 15.0);
      refresh(state);
      return st;
    }
  }
#else
  if (!options_.source.empty() && options_.source != "none")
    return Error{"this build has no device support (configure with ICOCAL_BUILD_DEVICES=ON)"};
#endif
  refresh(state);
  return Ok{};
}

void CaptureController::useDevice(const SensorIdentity& device, AppState& state) {
  state.device_identity = device;
  state.default_export_stem = defaultExportStem(device, currentUtc("%Y-%m-%d"));
  keeper_.useDevice(device, state);
}

Status CaptureController::connect(const std::string& spec, AppState& state, bool confirmed) {
  const std::string previous = link_.connected() ? state.device.spec : std::string();
  if (auto st = link_.connect(spec, state); !st) return st;
  if (!confirmed && keeper_.wouldSetAside(link_.identity())) {
    // Another sensor: its poses cannot join this session. Ask before setting it aside, with
    // the session's own sensor streaming again meanwhile.
    const std::string name = link_.identity().name;
    link_.disconnect(state);
    if (!previous.empty()) static_cast<void>(link_.connect(previous, state));
    const std::size_t n = session().observations().size();
    state.confirm = Confirmation{
        "Connect another sensor?",
        name + " is not the sensor of the current session (" + session().device().name + ", " +
            std::to_string(n) + " pose" + (n == 1 ? "" : "s") +
            "). Connecting it sets that session aside: it is kept and File \xe2\x86\x92 Recent "
            "sessions opens it again.",
        "Connect and set the session aside", Request{Action::kConnect, spec, 1}};
    return Ok{};
  }
  useDevice(link_.identity(), state);
  trail_.clear();
  recent_raw_.clear();
  // The simulator starts flat on the desk, in the user's hand.
  hand_ = HeldSensor{};
  touring_ = false;
  dragging_ = false;
  moveHand(state);
  return Ok{};
}

void CaptureController::moveHand(AppState& state) {
  SimulatorControl* sim = nullptr;
#ifdef ICOCAL_UI_WITH_DEVICES
  sim = link_.simulator();
#endif
  HandInput& in = state.hand;
  in.held = sim != nullptr && !touring_;
  in.touring = sim != nullptr && touring_;
  if (!sim) {
    in.turns.clear();
    dragging_ = false;
    return;
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  if ((in.drag_active || !in.turns.empty()) && touring_) {
    hand_.setHand(sim->orientation());  // take it over from the tour where it is
    touring_ = false;
    in.held = true;
    in.touring = false;
    state.say("You hold the sensor: the demo tour stopped", 4.0);
  }
  if (in.drag_active && (in.drag_begin || !dragging_)) {
    press_pose_ = hand_.hand();
    dragging_ = true;
  }
  if (in.drag_active) {
    // From the pose at the press, so the result depends only on where the pointer is.
    hand_.setHand(press_pose_);
    hand_.turn(arcballRotation(in.press, in.now, in.centre, in.radius, in.world_to_camera));
  } else {
    dragging_ = false;
  }
  for (const auto& [key, step] : in.turns) hand_.turn(keyTurn(key, step, in.world_to_camera));
  in.turns.clear();
  if (!touring_) sim->setOrientation(hand_.at(state.time_s));
#endif
}

void CaptureController::feed(std::span<const Sample> samples) {
  if (samples.empty()) return;
  session().feed(samples);
  for (const Sample& s : samples) {
    recent_raw_.push_back(s);
    if (recent_raw_.size() > kRecentRawSamples) recent_raw_.pop_front();
  }
}

void CaptureController::exportTo(const std::string& typed, ExportFormat format, AppState& state) {
  std::error_code ec;
  std::filesystem::path path = typed;
  if (path.is_relative()) path = std::filesystem::absolute(path, ec);
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const Status st = exportSession(session(), path.string(), format, state);
  if (!st) return;  // the Export panel shows why
  state.last_saved_path = path.string();
  state.export_directory = path.parent_path().string();
  state.settings.export_directory = state.export_directory;
  if (format == ExportFormat::kCalibrationFile) {
    state.verify_path = path.string();
    ++state.verify_path_revision;
  }
  state.say("Saved " + path.string(), 6.0);
}

void CaptureController::load(const std::string& path, AppState& state) {
  if (auto st = loadCalibration(path, state); !st) {
    state.load_message = st.error().message;
    return;
  }
  state.load_message.clear();
  state.say("Loaded " + path + ": hold the sensor still, |a| should read 1.000 g", 6.0);
}

void CaptureController::browse(const DialogRequest& request, Action then, int index,
                               AppState& state) {
  if (dialog_.running()) return;
  dialog_then_ = then;
  dialog_index_ = index;
  if (dialog_.start(request)) return;
  // No desktop dialog: the path is typed in the app.
  state.path_prompt = PathPrompt{request.title, request.initial_path, then, index};
}

void CaptureController::pollDialog(AppState& state) {
  auto answer = dialog_.poll();
  if (!answer) return;
  if (!*answer) {
    state.say("The file dialog failed (" + answer->error().message + "): type the path instead",
              10.0);
    return;
  }
  const std::string path = **answer;
  if (path.empty()) return;  // cancelled
  if (dialog_then_ == Action::kExport) {
    state.chosen_path = path;
    ++state.chosen_path_revision;
  }
  carryOut(Request{dialog_then_, path, dialog_index_}, state);
}

void CaptureController::pollRecording(AppState& state) {
  RecordingView& view = state.recording;
  if (recording_.running()) {
    view.running = true;
    view.progress = recording_.progress();
    view.reading = std::filesystem::path(recording_.path()).filename().string();
    state.animating = true;  // the progress bar moves
    return;
  }
  auto answer = recording_.poll();
  if (!answer) return;
  view.running = false;
  if (!*answer) {
    state.say(answer->error().message, 12.0);
    return;
  }
  view.summary = (*answer)->summary;
  view.warnings = (*answer)->warnings;
  session().startFromRecording(std::move((*answer)->base));
  state.say(
      "Started from " + view.reading + ": " +
          (session().recording()->top_up_targets.empty() ? std::string("no desk pose is needed")
                                                         : "take the highlighted desk targets"),
      8.0);
}

void CaptureController::update(AppState& state) {
  pollDialog(state);
  pollRecording(state);
  pollDeviceWrite(state);
  if (demo_ && !demo_->finished()) {
    // "finished", not "ended": the tour's last hold stays on screen, not greyed as stale.
    if (!demo_->next(buffer_)) state.device.status = "finished";
    feed(buffer_);
    state.device.samples += buffer_.size();
    state.device.measured_rate_hz = 100.0;
    buffer_.resize(8192);
  }
  if (link_.connected()) {
    // While the first-run guide is open nothing is captured behind it: the samples are read
    // (and recorded when recording) but not given to the session.
    const bool paused = state.show_guide;
    link_.drain(buffer_, state, [this, paused](std::span<const Sample> s) {
      if (!paused) feed(s);
    });
    link_.refreshStatus(state);
  }
  refresh(state);
}

void CaptureController::refresh(AppState& state) {
  if (!gravity_known_ || state.settings.gravity != gravity_choice_) {
    // loadSettings and the Local gravity window keep only valid choices; an invalid one would
    // leave gravity not set (and Results would say so), never a wrong number.
    gravity_choice_ = state.settings.gravity;
    gravity_known_ = true;
    auto g = gravitySettingFor(gravity_choice_);
    state.gravity = g ? *g : GravitySetting{};
  }
  state.snapshot = session().snapshot();
  const SessionSnapshot& s = state.snapshot;
  if (s.has_live_direction && s.stillness.t - trail_last_t_ >= kTrailSpacingS) {
    trail_.push_back({s.stillness.t, s.live_direction.normalized()});
    trail_last_t_ = s.stillness.t;
  }
  while (!trail_.empty() && trail_.front().first < s.stillness.t - kTrailSpanS) trail_.pop_front();
  std::vector<Vec3> trail;
  for (const auto& [t, d] : trail_) trail.push_back(d);
  state.sphere = sphereModelFrom(s, trail);
  if (s.revision != last_revision_) {
    last_revision_ = s.revision;
    ++state.design_revision;
  }
  if (state.loaded && !recent_raw_.empty()) {
    Sample mean;
    mean.axes = {0, 0, 0};
    for (const Sample& r : recent_raw_)
      for (int c = 0; c < 3; ++c)
        mean.axes[c] += r.axes[c] / static_cast<double>(recent_raw_.size());
    state.loaded->live_norm_g = state.loaded->file.calibratedG(mean).norm();
    state.loaded->live_uncalibrated_g = state.loaded->file.sensor.input.toG(mean).norm();
  }
  if (!state.notice.empty() && state.time_s > state.notice_until_s) state.notice.clear();
}

void CaptureController::refreshSources(AppState& state) {
  link_.refreshSources(state);
  last_enumeration_ = std::chrono::steady_clock::now();
}

bool CaptureController::poll(AppState& state) {
  bool changed = false;
  const auto now = std::chrono::steady_clock::now();
  // The list is refreshed every 2 s beside the UI thread (listing opens the devices' ports);
  // not while a Write to device runs, which needs the device's port.
  if (!options_.demo_tour && !device_write_.valid()) {
    std::vector<std::string> before;
    for (const SourceChoice& c : state.sources) before.push_back(c.spec + c.note);
    if (link_.collectListing(state)) {
      std::vector<std::string> after;
      for (const SourceChoice& c : state.sources) after.push_back(c.spec + c.note);
      changed = before != after;
    }
    if (now - last_enumeration_ >= std::chrono::seconds(2)) {
      link_.startListing();
      last_enumeration_ = now;
    }
  }
  if (link_.statusChanged()) changed = true;
  if (!state.notice.empty() && state.time_s > state.notice_until_s) changed = true;
  return changed;
}

bool CaptureController::streaming() const {
  if (demo_ && !demo_->finished()) return true;
  return link_.streaming();
}

bool CaptureController::demoFinished() const {
  return !demo_ || demo_->finished();
}

void CaptureController::apply(AppState& state) {
  const std::vector<Request> requests = std::move(state.requests);
  state.requests.clear();
  for (const Request& r : requests) carryOut(r, state);
  moveHand(state);
  if (!requests.empty()) refresh(state);
}

void CaptureController::carryOutSession(const Request& r, AppState& state) {
  Session& s = session();
  auto report = [&](const Status& st, const std::string& done) {
    if (!st)
      state.say(st.error().message, 10.0);
    else if (!done.empty())
      state.say(done, 4.0);
  };
  switch (r.action) {
    case Action::kCapture: {
      if (!state.device.connected || state.device.status == "ended" ||
          state.device.status == "disconnected" || state.device.status == "failed") {
        state.say("Not captured: no sensor is streaming. Connect one in the Device panel.", 8.0);
        break;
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
      break;
    }
    case Action::kUndo:
      report(s.undo(), "Removed the last pose");
      break;
    case Action::kRetake:
      report(s.retake(r.index),
             "Target " + std::to_string(r.index + 1) + " removed: hold it again to retake it");
      break;
    case Action::kClear:
      report(s.clear(), "All poses removed");
      break;
    default:
      break;
  }
}

void CaptureController::carryOut(const Request& r, AppState& state) {
  auto report = [&](const Status& st, const std::string& done) {
    if (!st)
      state.say(st.error().message, 10.0);
    else if (!done.empty())
      state.say(done, 4.0);
  };
  switch (r.action) {
    case Action::kCapture:
    case Action::kUndo:
    case Action::kRetake:
    case Action::kClear:
      carryOutSession(r, state);
      break;
    case Action::kToggleAutoCapture:
    case Action::kSetAutoCapture: {
      const bool on =
          r.action == Action::kSetAutoCapture ? r.index != 0 : !state.settings.auto_capture;
      state.settings.auto_capture = on;
      session().setMode(on ? CaptureMode::kAuto : CaptureMode::kManual);
      state.say(on ? "Auto-capture on" : "Auto-capture off: press Space to capture", 4.0);
      break;
    }
    case Action::kResetView:
      state.settings.camera.reset();
      break;
    case Action::kToggleHelp:
      state.show_help = !state.show_help;
      break;
    case Action::kQuit:
      state.quit = true;
      break;
    case Action::kFinishGuide:
      state.show_guide = false;
      state.settings.first_run_guide_done = true;
      break;
    case Action::kConnect: {
      if (options_.demo_tour) {
        state.say("The demo tour is running: restart without --demo-tour to use a device", 8.0);
        break;
      }
      const Status st = connect(r.text, state, r.index == 1);
      if (st) {
        state.connect_error.clear();
      } else {
        refreshSources(state);
        state.connect_error = connectError(r.text, st.error().message, state.sources);
        if (link_.connected())  // a spec that fails changes nothing
          state.connect_error += "\nStill connected to " + state.device.spec + ".";
        state.say("Could not connect to " + r.text + ": see the Device panel", 8.0);
      }
      break;
    }
    case Action::kNewSession: {
      if (r.index != 1 && askBeforeSettingAside("Start a new session?", "New session",
                                                Request{Action::kNewSession, {}, 1}, "is", state))
        break;
      keeper_.newSession(state);
      break;
    }
    case Action::kOpenSession: {
      if (r.index != 1 &&
          askBeforeSettingAside("Open another session?",
                                "Open " + std::filesystem::path(r.text).filename().string(),
                                Request{Action::kOpenSession, r.text, 1}, "is first", state))
        break;
      if (auto st = keeper_.openSession(r.text, state); !st) {
        state.say(st.error().message, 12.0);
        break;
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
      break;
    }
    case Action::kListSessions:
      state.recent_sessions = keeper_.recentSessions();
      break;
    case Action::kDisconnect:
      link_.disconnect(state);
      break;
    case Action::kRestartTour:
#ifdef ICOCAL_UI_WITH_DEVICES
      if (SimulatorControl* sim = link_.simulator()) {
        TourOptions tour;
        tour.endless = true;
        sim->playTour(tour);
        touring_ = true;
        state.say("Demo: the simulator tours the 12 targets by itself (drag it to take over)", 6.0);
      }
#endif
      break;
    case Action::kHoldSensor:
#ifdef ICOCAL_UI_WITH_DEVICES
      if (SimulatorControl* sim = link_.simulator(); sim && touring_) {
        hand_.setHand(sim->orientation());
        touring_ = false;
        state.say("You hold the sensor: drag it, or turn it with the arrow keys", 6.0);
      }
#endif
      break;
    case Action::kStartRecording:
      report(link_.startRecording(r.text, state), "Recording to " + r.text);
      break;
    case Action::kStopRecording:
      if (auto st = link_.stopRecording(state); !st) state.say(st.error().message, 10.0);
      break;
    case Action::kSaveCalibration: {  // Ctrl+S: what the Export panel shows
      const std::string path = !state.export_path.empty()
                                   ? state.export_path
                                   : state.export_directory + "/" + state.default_export_stem +
                                         kCalibrationFileExtension;
      exportTo(path,
               state.export_path.empty() ? ExportFormat::kCalibrationFile : state.export_format,
               state);
      break;
    }
    case Action::kExport:
      exportTo(r.text, static_cast<ExportFormat>(r.index), state);
      break;
    case Action::kLoadCalibration:
      load(r.text, state);
      break;
    case Action::kBrowseExport: {
      DialogRequest d;
      d.kind = DialogKind::kSave;
      d.title = "Save the calibration";
      d.initial_path = r.text;
      browse(d, Action::kExport, r.index, state);
      break;
    }
    case Action::kBrowseLoad: {
      DialogRequest d;
      d.title = "Verify a calibration file";
      d.initial_path = r.text.empty() ? state.export_directory + "/" : r.text;
      d.filter_name = "Calibration files";
      d.filter_glob = std::string("*") + kCalibrationFileExtension;
      browse(d, Action::kLoadCalibration, -1, state);
      break;
    }
    case Action::kBrowseSession: {
      DialogRequest d;
      d.title = "Open a session (journal)";
      d.initial_path =
          keeper_.journalPath().empty()
              ? stateDirectory() + "/"
              : std::filesystem::path(keeper_.journalPath()).parent_path().string() + "/";
      d.filter_name = "Session journals";
      d.filter_glob = "*.jsonl";
      browse(d, Action::kOpenSession, -1, state);
      break;
    }
    case Action::kOpenFolder:
      if (auto st = openFolder(r.text); !st) state.say(st.error().message, 8.0);
      break;
    case Action::kUnloadCalibration:
      state.loaded.reset();
      break;
    case Action::kBrowseRecording: {
      DialogRequest d;
      d.title = "Start from a recording";
      d.initial_path = state.export_directory + "/";
      d.filter_name = "Recordings and autocal results";
      d.filter_glob = "*.cwa *.gt3x *.bin *.csv *.icocal.json";
      browse(d, Action::kStartFromRecording, -1, state);
      break;
    }
    case Action::kStartFromRecording:
      if (auto st = recording_.start(r.text); !st) {
        state.say(st.error().message, 8.0);
      } else {
        state.recording = RecordingView{};
        state.recording.running = true;
        state.recording.reading = std::filesystem::path(r.text).filename().string();
      }
      break;
    case Action::kCancelRecording:
      recording_.cancel();
      break;
    case Action::kForgetRecording:
      session().forgetRecording();
      state.recording = RecordingView{};
      break;
    case Action::kWriteToDevice:
      writeToDevice(r, state);
      break;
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

// Export → Write to device: the session's calibration into the connected Axivity's metadata
// (`icocal send`'s path), asked first. The source is closed (the port is the device's one
// line, and stop() restores its rate code), the write and the read-back run beside the UI
// thread, then the device is connected again.
void CaptureController::writeToDevice(const Request& r, AppState& state) {
  DeviceWriteView& view = state.device_write;
  if (device_write_.valid()) return;  // one write at a time
  const std::string spec = r.text.empty() ? state.device.spec : r.text;
  if (spec.rfind("axivity:", 0) != 0) {
    view = {false, false,
            "Only an Axivity AX3 or AX6 keeps a calibration: connect one in the Device panel."};
    return;
  }
  auto file = sessionCalibrationFile(session(), state.gravity);
  if (!file) {
    view = {false, false, "Nothing to write yet: " + file.error().message + "."};
    return;
  }
  auto value = icocalKeyValueFor(*file, "The session's calibration");
  if (!value) {
    view = {false, false, "Not written: " + value.error().message + "."};
    return;
  }
  const SessionSnapshot& snap = session().snapshot();
  if (!snap.verdict.good_enough) {
    std::string why;
    for (const std::string& reason : snap.verdict.reasons)
      why += (why.empty() ? "" : "; ") + reason;
    view = {false, false,
            "Not written: the calibration is not good enough yet" +
                (why.empty() ? std::string(".") : " (" + why + ").") +
                " A device should carry only a calibration that passed."};
    return;
  }
  if (r.index != 1) {
    state.confirm = Confirmation{
        "Write the calibration to the device?",
        "The calibration of this session (S and O) goes into the metadata of " + state.device.name +
            " as one key, _icocal; every other key there stays as it is. The device stops "
            "streaming while it is written and read back, then streams again. Its next "
            "recording's header will carry the key.",
        "Write to device", Request{Action::kWriteToDevice, spec, 1}};
    return;
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  link_.waitForListing();  // it may have the port open
  link_.disconnect(state);
  device_write_spec_ = spec;
  const Calibration calibration = file->calibration();
  std::string date;
  for (const char ch : file->created)
    if (ch >= '0' && ch <= '9' && date.size() < 8) date += ch;
  const std::string target = spec.substr(8);
  view = {true, false, "Writing to the device\xe2\x80\xa6"};
  device_write_ =
      std::async(std::launch::async, [target, calibration, date]() -> Result<std::string> {
        auto sent = axivity::sendCalibration(target, calibration, date);
        if (!sent) return sent.error();
        return "Written to " + std::string(sent->identity.ax6() ? "AX6 " : "AX3 ") +
               sent->identity.device_id +
               " and read back: its metadata now carries the calibration of " + date.substr(0, 4) +
               "-" + date.substr(4, 2) + "-" + date.substr(6, 2) +
               ", and every other key as before (" + std::to_string(sent->after.size()) +
               " of 448 characters used).";
      });
#else
  view = {false, false, "This build has no device support: nothing can be written."};
#endif
}

void CaptureController::pollDeviceWrite(AppState& state) {
  if (!device_write_.valid()) return;
  state.animating = true;
  if (device_write_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  Result<std::string> outcome = device_write_.get();
  DeviceWriteView& view = state.device_write;
  view.running = false;
  view.ok = outcome.ok();
  view.message = outcome ? *outcome : "Not written: " + outcome.error().message;
  if (auto st = connect(device_write_spec_, state, true); !st)
    state.say("Could not connect to the device again: " + st.error().message, 12.0);
}

}  // namespace icocal::ui
