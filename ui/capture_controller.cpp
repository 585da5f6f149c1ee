#include "ui/capture_controller.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "ui/settings.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include "device/recorder.hpp"
#include "device/source.hpp"
#endif

namespace icocal::ui {

namespace {

constexpr double kTrailSpanS = 1.5;      ///< the trail shows the last 1.5 s of motion
constexpr double kTrailSpacingS = 0.05;  ///< one trail point per 50 ms of stream time
constexpr std::size_t kRecentRawSamples = 32;

bool sameDevice(const SensorIdentity& a, const SensorIdentity& b) {
  return a.transport == b.transport && a.vid == b.vid && a.pid == b.pid && a.serial == b.serial &&
         a.input.sensitivity == b.input.sensitivity && a.input.zero == b.input.zero;
}

SensorIdentity demoIdentity(const SimulatedSensor& sensor) {
  SensorIdentity d;
  d.name = "simulated ADXL345 (demo tour)";
  d.transport = "sim";
  d.serial = "demo-7";
  d.units = "counts";
  d.input = sensor.units;
  d.rate_hz = 100.0;
  return d;
}

/// A time stamp for the names of set-aside journals.
std::string nowStamp() {
  return currentUtc("%Y%m%d-%H%M%S");
}

}  // namespace

std::string defaultExportStem(const SensorIdentity& device, const std::string& date_iso) {
  auto clean = [](const std::string& s) {
    std::string out;
    for (char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (std::isalnum(u) || c == '-')
        out.push_back(c);
      else if (!out.empty() && out.back() != '-')
        out.push_back('-');
    }
    while (!out.empty() && out.back() == '-') out.pop_back();
    while (!out.empty() && out.front() == '-') out.erase(out.begin());
    return out;
  };
  std::string stem = clean(device.name.empty() ? device.transport : device.name);
  if (stem.empty()) stem = "sensor";
  if (const std::string serial = clean(device.serial); !serial.empty()) stem += "_" + serial;
  if (!date_iso.empty()) stem += "_" + date_iso;
  return stem;
}

CaptureController::CaptureController(const AppOptions& options, AppState& state)
    : options_(options) {
  const bool headless = !options.screenshot_path.empty() || options.bench_frames > 0;
  demo_samples_per_frame_ = options.demo_samples_per_frame > 0 ? options.demo_samples_per_frame
                            : headless                         ? kDemoSamplesPerFrameHeadless
                                                               : kDemoSamplesPerFrameInteractive;
  state.demo_tour = options.demo_tour;
  buffer_.resize(8192);
}

CaptureController::~CaptureController() {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (recorder_) (void)recorder_->close();
  if (source_) source_->stop();
#endif
}

Status CaptureController::start(AppState& state) {
  // The journal: --journal, or (unless ephemeral) the one in the XDG state directory.
  journal_path_ = options_.journal;
  if (journal_path_.empty() && !options_.ephemeral && !options_.demo_tour)
    journal_path_ = stateDirectory() + "/session.jsonl";
  if (!journal_path_.empty()) {
    std::error_code ec;
    const std::filesystem::path p(journal_path_);
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
    if (std::filesystem::exists(p, ec)) {
      auto reopened = Session::reopen(journal_path_);
      if (reopened) {
        session_ = std::move(*reopened);
        const std::size_t n = session_.observations().size();
        if (n > 0)
          state.say("Reopened the last session with " + std::to_string(n) + " captured pose" +
                        (n == 1 ? "" : "s") + " (" + journal_path_ + ")",
                    10.0);
      } else {
        const std::string kept = journal_path_ + ".unreadable-" + nowStamp();
        std::filesystem::rename(p, kept, ec);
        state.say("The last session file could not be read (" + reopened.error().message +
                      "); it is kept as " + kept + " and a new session starts",
                  15.0);
      }
    }
    if (session_.snapshot().journal_path.empty()) {
      if (auto st = session_.startJournal(journal_path_); !st) {
        state.say("Not journaling: " + st.error().message, 15.0);
        journal_path_.clear();
      }
    }
  }
  state.settings.auto_capture = state.settings.auto_capture || options_.demo_tour;
  session_.setMode(state.settings.auto_capture ? CaptureMode::kAuto : CaptureMode::kManual);

  if (options_.demo_tour) {
    TourOptions tour;
    tour.seed = 7;
    tour.hold_s = 3.0;
    tour.move_s = 2.0;
    tour.tilt_error_deg = 3.0;
    const SimulatedSensor sensor = SimulatedSensor::adxl345(7);
    demo_ = std::make_unique<SimulatedTour>(sensor, tour);
    useDevice(demoIdentity(sensor), state);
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
  if (sameDevice(session_.device(), device)) return;
  const std::size_t n = session_.observations().size();
  if (n == 0 && journal_path_.empty()) {
    session_ = Session(device, session_.options());
    return;
  }
  // A different sensor: its poses cannot be mixed with the others. Keep the old session's
  // journal under a dated name and start a new one.
  std::string kept;
  if (!journal_path_.empty()) {
    session_ = Session(device, session_.options());  // closes the old journal
    std::error_code ec;
    if (n > 0) {
      kept = journal_path_.substr(0, journal_path_.size() - 6) + "-" + nowStamp() + ".jsonl";
      std::filesystem::rename(journal_path_, kept, ec);
    } else {
      std::filesystem::remove(journal_path_, ec);
    }
    if (auto st = session_.startJournal(journal_path_); !st) {
      state.say("Not journaling: " + st.error().message, 15.0);
      journal_path_.clear();
    }
  } else {
    session_ = Session(device, session_.options());
  }
  session_.setMode(state.settings.auto_capture ? CaptureMode::kAuto : CaptureMode::kManual);
  if (n > 0)
    state.say("New session for " + device.name + "; the previous " + std::to_string(n) +
                  " poses are kept" + (kept.empty() ? "" : " in " + kept),
              12.0);
}

Status CaptureController::connect(const std::string& spec, AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  disconnect(state);
  SourceOptions o;
  o.sim_tour = true;
  o.sim_tour_options.endless = true;
  o.profile = options_.profile;
  auto opened = openSource(spec, o);
  if (!opened) return Error{"cannot open " + spec + ": " + opened.error().message};
  source_ = std::move(*opened);
  if (auto st = source_->start(); !st) {
    source_.reset();
    return Error{"cannot start " + spec + ": " + st.error().message};
  }
  useDevice(source_->info().identity(), state);
  state.device = {};
  state.device.connected = true;
  state.device.spec = spec;
  state.settings.last_source = spec;
  rate_start_ = std::chrono::steady_clock::now();
  rate_samples_ = 0;
  trail_.clear();
  recent_raw_.clear();
  refreshDeviceStatus(state);
  return Ok{};
#else
  (void)state;
  return Error{"cannot open " + spec + ": this build has no device support"};
#endif
}

void CaptureController::disconnect(AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (recorder_) {
    if (auto st = recorder_->close(); !st) state.say("Recording: " + st.error().message, 12.0);
    recorder_.reset();
  }
  if (source_) {
    source_->stop();
    source_.reset();
  }
#endif
  state.device = {};
}

void CaptureController::feed(const Sample* samples, std::size_t count, AppState& state) {
  if (count == 0) return;
  session_.feed(std::span<const Sample>(samples, count));
  for (std::size_t i = 0; i < count; ++i) {
    recent_raw_.push_back(samples[i]);
    if (recent_raw_.size() > kRecentRawSamples) recent_raw_.pop_front();
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  if (recorder_) {
    if (auto st = recorder_->write(std::span<const Sample>(samples, count)); !st) {
      state.say("Recording stopped: " + st.error().message, 15.0);
      recorder_.reset();
    }
  }
#else
  (void)state;
#endif
}

void CaptureController::update(AppState& state) {
  if (demo_ && !demo_done_) {
    std::size_t n = 0;
    for (int i = 0; i < demo_samples_per_frame_; ++i) {
      if (!demo_->next(buffer_[n])) {
        demo_done_ = true;
        state.device.status = "ended";
        break;
      }
      ++n;
    }
    feed(buffer_.data(), n, state);
    state.device.samples += n;
    state.device.measured_rate_hz = 100.0;
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  if (source_) {
    std::size_t total = 0;
    for (int round = 0; round < 16; ++round) {  // at most 16 × 8192 samples a frame
      const std::size_t n = source_->read(buffer_);
      feed(buffer_.data(), n, state);
      total += n;
      if (n < buffer_.size()) break;
    }
    rate_samples_ += total;
    refreshDeviceStatus(state);
  }
#endif
  refresh(state);
}

void CaptureController::refreshDeviceStatus(AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (!source_) return;
  const DeviceInfo& info = source_->info();
  const SourceCounters c = source_->counters();
  DeviceStatusView& d = state.device;
  d.connected = true;
  d.is_simulator = source_->simulator() != nullptr;
  d.name = info.name;
  d.transport = transportName(info.transport);
  d.serial = info.serial;
  d.status = statusName(source_->status());
  d.message = source_->statusMessage();
  d.nominal_rate_hz = info.rate_hz;
  d.samples = c.samples;
  d.dropped = c.dropped_gap + c.dropped_full;
  d.malformed = c.malformed;
  d.reconnects = c.reconnects;
  d.recording = recorder_ != nullptr;
  d.recorded = recorder_ ? recorder_->written() : 0;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - rate_start_).count();
  if (elapsed >= 1.0) {
    d.measured_rate_hz = static_cast<double>(rate_samples_) / elapsed;
    rate_samples_ = 0;
    rate_start_ = now;
  }
#else
  (void)state;
#endif
}

void CaptureController::refresh(AppState& state) {
  state.snapshot = session_.snapshot();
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
#ifdef ICOCAL_UI_WITH_DEVICES
  std::vector<SourceChoice> choices;
  for (const SourceEntry& e : enumerateSources()) {
    SourceChoice c;
    c.spec = e.spec;
    c.label = e.info.name.empty() ? e.spec : e.info.name;
    if (!e.info.serial.empty() && e.spec != "sim") c.label += " (" + e.info.serial + ")";
    c.note = e.note;
    if (!e.matched && c.note.empty() && e.info.transport != Transport::Serial)
      c.note = "no device profile matches it";
    choices.push_back(std::move(c));
  }
  state.sources = std::move(choices);
#else
  state.sources.clear();
#endif
  last_enumeration_ = std::chrono::steady_clock::now();
}

bool CaptureController::poll(AppState& state) {
  bool changed = false;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_enumeration_ >= std::chrono::seconds(2) && !options_.demo_tour) {
    std::vector<std::string> before;
    for (const SourceChoice& c : state.sources) before.push_back(c.spec + c.note);
    refreshSources(state);
    std::vector<std::string> after;
    for (const SourceChoice& c : state.sources) after.push_back(c.spec + c.note);
    changed = before != after;
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  if (source_) {
    const std::string status = statusName(source_->status());
    if (status != last_status_) {
      last_status_ = status;
      changed = true;
    }
  }
#endif
  if (!state.notice.empty() && state.time_s > state.notice_until_s) changed = true;
  return changed;
}

bool CaptureController::streaming() const {
  if (demo_ && !demo_done_) return true;
#ifdef ICOCAL_UI_WITH_DEVICES
  if (source_ && source_->status() == ConnectionStatus::Streaming) return true;
#endif
  return false;
}

bool CaptureController::demoFinished() const {
  return !demo_ || demo_done_;
}

void CaptureController::apply(AppState& state) {
  const std::vector<Request> requests = std::move(state.requests);
  state.requests.clear();
  for (const Request& r : requests) carryOut(r, state);
  if (!requests.empty()) refresh(state);
}

void CaptureController::carryOut(const Request& r, AppState& state) {
  auto report = [&](const Status& st, const std::string& done) {
    if (!st)
      state.say(st.error().message, 10.0);
    else if (!done.empty())
      state.say(done, 4.0);
  };
  switch (r.action) {
    case Action::kCapture: {
      auto captured = session_.captureNow();
      if (!captured) {
        state.say("Not captured: " + captured.error().message, 8.0);
      } else {
        const int target = session_.observations()[*captured].target;
        state.say(target >= 0 ? "Captured target " + std::to_string(target + 1)
                              : std::string("Captured a free pose"),
                  4.0);
      }
      break;
    }
    case Action::kUndo:
      report(session_.undo(), "Removed the last pose");
      break;
    case Action::kRetake:
      report(session_.retake(r.index),
             "Target " + std::to_string(r.index + 1) + " removed: hold it again to retake it");
      break;
    case Action::kClear:
      report(session_.clear(), "All poses removed");
      break;
    case Action::kToggleAutoCapture:
    case Action::kSetAutoCapture: {
      const bool on =
          r.action == Action::kSetAutoCapture ? r.index != 0 : !state.settings.auto_capture;
      state.settings.auto_capture = on;
      session_.setMode(on ? CaptureMode::kAuto : CaptureMode::kManual);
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
      report(connect(r.text, state), "");
      break;
    }
    case Action::kDisconnect:
      disconnect(state);
      break;
    case Action::kRestartTour:
#ifdef ICOCAL_UI_WITH_DEVICES
      if (source_ && source_->simulator()) {
        TourOptions tour;
        tour.endless = true;
        source_->simulator()->playTour(tour);
        state.say("The simulator tours the 12 targets again", 4.0);
      }
#endif
      break;
    case Action::kStartRecording: {
#ifdef ICOCAL_UI_WITH_DEVICES
      if (!source_) {
        state.say("Connect a source before recording", 6.0);
        break;
      }
      auto rec = CsvRecorder::create(r.text, source_->info(), false);
      if (!rec) {
        state.say("Cannot record: " + rec.error().message, 10.0);
        break;
      }
      recorder_ = std::make_unique<CsvRecorder>(std::move(*rec));
      state.device.recording_path = r.text;
      state.say("Recording to " + r.text, 4.0);
#else
      state.say("This build has no device support: nothing to record", 6.0);
#endif
      break;
    }
    case Action::kStopRecording:
#ifdef ICOCAL_UI_WITH_DEVICES
      if (recorder_) {
        const std::size_t n = recorder_->written();
        report(recorder_->close(),
               "Recorded " + std::to_string(n) + " samples to " + state.device.recording_path);
        recorder_.reset();
      }
#endif
      break;
    case Action::kSaveCalibration: {
      const std::string dir =
          state.settings.export_directory.empty() ? "." : state.settings.export_directory;
      const std::string path = dir + "/" + state.default_export_stem + kCalibrationFileExtension;
      auto st = exportTo(path, ExportFormat::kCalibrationFile, state);
      report(st, "Saved " + path);
      break;
    }
    case Action::kExport: {
      auto st = exportTo(r.text, static_cast<ExportFormat>(r.index), state);
      report(st, "Saved " + r.text);
      break;
    }
    case Action::kLoadCalibration: {
      auto file = readCalibrationFile(r.text);
      if (!file) {
        state.say(file.error().message, 12.0);
        state.loaded.reset();
        break;
      }
      state.loaded = LoadedCalibration{r.text, std::move(*file)};
      state.say("Loaded " + r.text + ": hold the sensor still, |a| should read 1.000 g", 6.0);
      break;
    }
    case Action::kUnloadCalibration:
      state.loaded.reset();
      break;
  }
}

Status CaptureController::exportTo(const std::string& path, ExportFormat format, AppState& state) {
  const SessionSnapshot& s = session_.snapshot();
  if (!s.fit)
    return Error{"nothing to save yet: " + (s.no_fit_reason.empty()
                                                ? std::string("capture at least 9 poses")
                                                : s.no_fit_reason)};
  auto file = makeCalibrationFile(session_.device(), *s.fit, session_.observations());
  if (!file) return Error{"cannot save: " + file.error().message};
  Status st = Ok{};
  if (format == ExportFormat::kCalibrationFile) {
    st = writeCalibrationFile(path, *file);
  } else {
    const std::string text =
        format == ExportFormat::kCHeader ? calibrationCHeader(*file) : observationsCsv(*file);
    const std::string temporary = path + ".tmp";
    {
      std::ofstream out(temporary, std::ios::trunc | std::ios::binary);
      if (!out)
        return Error{"cannot write " + path + ": check the directory exists and is writable"};
      out << text;
      if (!out.flush()) return Error{"cannot write " + path + ": disk full?"};
    }
    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) return Error{"cannot write " + path + ": " + ec.message()};
  }
  if (st) {
    state.export_ok = true;
    state.export_message = "Saved " + path;
  } else {
    state.export_ok = false;
    state.export_message = st.error().message;
  }
  return st;
}

}  // namespace icocal::ui
