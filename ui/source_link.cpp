#include "ui/source_link.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include "device/recorder.hpp"
#include "device/source.hpp"
#endif

namespace icocal::ui {

SourceLink::SourceLink(std::string profile) : profile_(std::move(profile)) {}

SourceLink::~SourceLink() {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (recorder_) (void)recorder_->close();
  if (source_) source_->stop();
#endif
}

Status SourceLink::connect(const std::string& spec, AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  disconnect(state);
  SourceOptions o;  // a simulator opens held still, flat, in the user's hand
  o.profile = profile_;
  auto opened = openSource(spec, o);
  if (!opened) return Error{"cannot open " + spec + ": " + opened.error().message};
  source_ = std::move(*opened);
  if (auto st = source_->start(); !st) {
    source_.reset();
    return Error{"cannot start " + spec + ": " + st.error().message};
  }
  state.device = {};
  state.device.connected = true;
  state.device.spec = spec;
  state.settings.last_source = spec;
  rate_start_ = std::chrono::steady_clock::now();
  rate_samples_ = 0;
  refreshStatus(state);
  return Ok{};
#else
  (void)state;
  return Error{"cannot open " + spec + ": this build has no device support"};
#endif
}

void SourceLink::disconnect(AppState& state) {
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

SensorIdentity SourceLink::identity() const {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (source_) return source_->info().identity();
#endif
  return {};
}

std::size_t SourceLink::readInto(std::vector<Sample>& buffer) {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (source_) return source_->read(buffer);
#else
  (void)buffer;
#endif
  return 0;
}

void SourceLink::record(std::span<const Sample> samples, AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (!recorder_) return;
  if (auto st = recorder_->write(samples); !st) {
    state.say("Recording stopped: " + st.error().message, 15.0);
    recorder_.reset();
  }
#else
  (void)samples;
  (void)state;
#endif
}

void SourceLink::refreshStatus(AppState& state) {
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

void SourceLink::refreshSources(AppState& state) {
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
}

bool SourceLink::statusChanged() {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (source_) {
    const std::string status = statusName(source_->status());
    if (status != last_status_) {
      last_status_ = status;
      return true;
    }
  }
#endif
  return false;
}

bool SourceLink::streaming() const {
#ifdef ICOCAL_UI_WITH_DEVICES
  return source_ && source_->status() == ConnectionStatus::Streaming;
#else
  return false;
#endif
}

SimulatorControl* SourceLink::simulator() {
#ifdef ICOCAL_UI_WITH_DEVICES
  return source_ ? source_->simulator() : nullptr;
#else
  return nullptr;
#endif
}

Status SourceLink::startRecording(const std::string& path, AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (!source_) return Error{"Connect a source before recording"};
  auto rec = CsvRecorder::create(path, source_->info(), false);
  if (!rec) return Error{"Cannot record: " + rec.error().message};
  recorder_ = std::make_unique<CsvRecorder>(std::move(*rec));
  state.device.recording_path = path;
  return Ok{};
#else
  (void)path;
  (void)state;
  return Error{"This build has no device support: nothing to record"};
#endif
}

Status SourceLink::stopRecording(AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (!recorder_) return Ok{};
  const std::size_t n = recorder_->written();
  Status st = recorder_->close();
  recorder_.reset();
  if (!st) return st;
  state.say("Recorded " + std::to_string(n) + " samples to " + state.device.recording_path, 4.0);
#else
  (void)state;
#endif
  return Ok{};
}

}  // namespace icocal::ui
