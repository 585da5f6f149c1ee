#include "ui/control/source_link.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include <cstdio>

#include "device/axivity.hpp"
#include "device/recorder.hpp"
#include "device/source.hpp"
#endif

namespace icocal::ui {

SourceLink::SourceLink(std::string profile, double sim_pose_error_g, double sim_noise_correlation_s,
                       double sim_speed)
    : profile_(std::move(profile)),
      sim_pose_error_g_(sim_pose_error_g),
      sim_noise_correlation_s_(sim_noise_correlation_s),
      sim_speed_(sim_speed) {}

SourceLink::~SourceLink() {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (recorder_) (void)recorder_->close();
  if (source_) source_->stop();
#endif
}

Status SourceLink::connect(const std::string& spec, AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  waitForListing();  // a listing beside the UI thread may have the device's port open
  SourceOptions o;   // a simulator opens held still, flat, in the user's hand
  o.profile = profile_;
  o.sim_pose_error_g = sim_pose_error_g_;
  o.sim_noise_correlation_s = sim_noise_correlation_s_;
  o.sim_speed = sim_speed_;
  // A mistyped or absent device changes nothing: the one connected keeps streaming.
  const auto openAndStart =
      [&](std::unique_ptr<ImuSource> source) -> Result<std::unique_ptr<ImuSource>> {
    if (auto st = source->open(); !st)
      return Error{"cannot open " + spec + ": " + st.error().message};
    if (auto st = source->start(); !st)
      return Error{"cannot start " + spec + ": " + st.error().message};
    return source;
  };
  auto made = makeSource(spec, o);
  if (!made) return Error{"cannot open " + spec + ": " + made.error().message};
  auto next = openAndStart(std::move(*made));
  const std::string previous = state.device.spec;
  const bool holds_port = source_ && previous != "sim" && previous.rfind("sim:", 0) != 0 &&
                          previous.rfind("replay:", 0) != 0;
  if (!next && holds_port) {
    // Perhaps the same device under another name, whose port the open one holds: close it,
    // try again, and reopen the old one if the new one still fails.
    disconnect(state);
    if (auto again = makeSource(spec, o)) next = openAndStart(std::move(*again));
    if (!next) {
      const Error failed = next.error();
      if (!previous.empty()) static_cast<void>(connect(previous, state));  // as it was
      return failed;
    }
  }
  if (!next) return next.error();
  disconnect(state);
  source_ = std::move(*next);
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

#ifdef ICOCAL_UI_WITH_DEVICES
namespace {

// An Axivity's entry: what it answered (the note's "; "-separated parts: ID, battery, clock,
// rate code) and the recording on its drive, as rows. Its note is what it said of itself, not
// why it cannot be used, unless its port could not be asked.
void describeAxivity(const SourceEntry& e, const std::vector<axivity::FoundDevice>& found,
                     SourceChoice& c) {
  c.details.push_back({"Serial", e.info.serial});
  const bool answered = e.note.rfind("ID ", 0) == 0;
  if (answered) {
    std::string rest = e.note;
    while (!rest.empty()) {
      const std::size_t at = rest.find("; ");
      const std::string part = rest.substr(0, at);
      rest = at == std::string::npos ? std::string() : rest.substr(at + 2);
      if (part.rfind("ID ", 0) == 0) c.details.push_back({"ID", part.substr(3)});
      if (part.rfind("battery ", 0) == 0) c.details.push_back({"Battery", part.substr(8)});
      if (part.rfind("clock ", 0) == 0) c.details.push_back({"Clock", part.substr(6)});
      if (part.rfind("rate code ", 0) == 0) c.details.push_back({"Rate code", part.substr(10)});
    }
    c.note.clear();
  }
  for (const axivity::FoundDevice& d : found) {
    if (d.serial != e.info.serial) continue;
    if (d.data_file.empty()) {
      if (!d.block.empty()) c.details.push_back({"Drive", d.block + " (not mounted)"});
      break;
    }
    char text[160];
    if (!d.recording_start.empty()) {
      std::snprintf(text, sizeof text, "from %s, %.1f h, %.1f MB", d.recording_start.c_str(),
                    d.recording_s / 3600.0, static_cast<double>(d.data_size) / 1e6);
    } else {
      std::snprintf(text, sizeof text, "no data yet, %.1f MB",
                    static_cast<double>(d.data_size) / 1e6);
    }
    c.details.push_back({"Recording", text});
    if (d.recording_has_icocal_key)
      c.details.push_back({"", "its header carries an icocal calibration"});
    if (!d.recording_start.empty()) c.recording_path = d.data_file;
    break;
  }
}

}  // namespace
#endif

#ifdef ICOCAL_UI_WITH_DEVICES
namespace {

// What can be opened now, as the Device panel lists it (any thread: it opens the devices'
// ports to ask them, e.g. an Axivity's ID, battery, clock and rate).
std::vector<SourceChoice> listChoices() {
  std::vector<SourceChoice> choices;
  const std::vector<SourceEntry> entries = enumerateSources();
  std::vector<axivity::FoundDevice> found;
  for (const SourceEntry& e : entries)
    if (e.spec.rfind("axivity:", 0) == 0 && found.empty()) found = axivity::findDevices();
  for (const SourceEntry& e : entries) {
    SourceChoice c;
    c.spec = e.spec;
    c.label = e.info.name.empty() ? e.spec : e.info.name;
    if (!e.info.serial.empty() && e.spec != "sim" && e.spec.rfind("axivity:", 0) != 0)
      c.label += " (" + e.info.serial + ")";
    c.note = e.spec == "sim" ? std::string() : e.note;  // the simulator's is a description
    if (e.spec.rfind("axivity:", 0) == 0) describeAxivity(e, found, c);
    if (!e.matched && c.note.empty() && e.info.transport != Transport::Serial)
      c.note = "no device profile matches it";
    choices.push_back(std::move(c));
  }
  return choices;
}

}  // namespace
#endif

void SourceLink::useChoices(std::vector<SourceChoice> choices, AppState& state) {
  for (SourceChoice& c : choices) {
    if (c.spec.rfind("axivity:", 0) != 0) continue;
    const bool ours = source_ && state.device.spec == c.spec;
    if (ours && axivity_answers_.count(c.spec)) {
      // Connected to it, its port is ours: what it said before it was opened still holds.
      c = axivity_answers_[c.spec];
      continue;
    }
    if (c.note.empty()) axivity_answers_[c.spec] = c;
    if (ours) c.note.clear();  // held by this app, not by another program
  }
  state.sources = std::move(choices);
  ++state.sources_revision;
}

void SourceLink::refreshSources(AppState& state) {
#ifdef ICOCAL_UI_WITH_DEVICES
  waitForListing();
  useChoices(listChoices(), state);
#else
  state.sources.clear();
#endif
}

void SourceLink::startListing() {
#ifdef ICOCAL_UI_WITH_DEVICES
  if (!listing_.valid()) listing_ = std::async(std::launch::async, listChoices);
#endif
}

bool SourceLink::collectListing(AppState& state) {
  if (!listing_.valid() || listing_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return false;
  useChoices(listing_.get(), state);
  return true;
}

void SourceLink::waitForListing() {
  if (listing_.valid()) listing_.wait();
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
