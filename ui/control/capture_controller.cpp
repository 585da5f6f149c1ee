#include "ui/control/capture_controller.hpp"

#include "ui/desktop/settings.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include "device/source.hpp"
#endif

namespace icocal::ui {

namespace {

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

}  // namespace

CaptureController::CaptureController(const AppOptions& options, AppState& state)
    : options_(options),
      keeper_(journalPathFor(options)),
      link_(options.profile, options.sim_pose_error_g, options.sim_noise_correlation_s,
            options.sim_speed) {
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
  live_.clear();
  // The simulator starts flat on the desk, in the user's hand.
  hand_.reset();
  moveHand(state);
  return Ok{};
}

void CaptureController::moveHand(AppState& state) {
  SimulatorControl* sim = nullptr;
#ifdef ICOCAL_UI_WITH_DEVICES
  sim = link_.simulator();
#endif
  hand_.move(sim, state);
}

void CaptureController::feed(std::span<const Sample> samples) {
  if (samples.empty()) return;
  session().feed(samples);
  live_.feed(samples);
}

void CaptureController::update(AppState& state) {
  if (auto chosen = files_.poll(state)) carryOut(*chosen, state);
  showRecordingStart(recording_, session(), state);
  if (auto spec = device_write_.poll(state)) {
    if (auto st = connect(*spec, state, true); !st)
      state.say("Could not connect to the device again: " + st.error().message, 12.0);
  }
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
  live_.refresh(session(), state);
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
  if (!options_.demo_tour && !device_write_.running()) {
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

}  // namespace icocal::ui
