#include "ui/control/session_keeper.hpp"

#include <algorithm>
#include <filesystem>

#include "core/capture/journal.hpp"
#include "core/capture/stillness.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/recording_base.hpp"

namespace icocal::ui {

namespace {

bool sameDevice(const SensorIdentity& a, const SensorIdentity& b) {
  return a.transport == b.transport && a.vid == b.vid && a.pid == b.pid && a.serial == b.serial &&
         a.input.sensitivity == b.input.sensitivity && a.input.zero == b.input.zero;
}

/// The session options for a new device: the stillness threshold follows the device's noise
/// (core/capture/stillness.hpp), unless it was changed from the previous device's default.
SessionOptions optionsForDevice(const SessionOptions& current, const SensorIdentity& previous,
                                const SensorIdentity& device) {
  SessionOptions o = current;
  const double window = o.stillness.window_s;
  if (o.stillness.max_sd_g == stillThresholdForNoise(previous.noise_g, previous.rate_hz, window))
    o.stillness.max_sd_g = stillThresholdForNoise(device.noise_g, device.rate_hz, window);
  return o;
}

/// A time stamp for the names of set-aside journals.
std::string nowStamp() {
  return currentUtc("%Y%m%d-%H%M%S");
}

}  // namespace

SessionKeeper::SessionKeeper(std::string journal_path) : journal_path_(std::move(journal_path)) {}

void SessionKeeper::startJournal(AppState& state) {
  if (auto st = session_.startJournal(journal_path_); !st) {
    state.say("Not journaling: " + st.error().message, 15.0);
    journal_path_.clear();
  }
}

std::string SessionKeeper::showRecording(AppState& state) const {
  if (state.recording.running) return {};  // a recording being read replaces it when done
  state.recording = RecordingView{};
  const auto& recording = session_.recording();
  if (!recording) return {};
  state.recording.reading = recording->label;
  state.recording.summary = recordingBaseSummary(*recording);
  return " and the " + std::to_string(recording->bouts.size()) + " still bouts of " +
         recording->label;
}

void SessionKeeper::start(AppState& state) {
  if (journal_path_.empty()) return;
  std::error_code ec;
  const std::filesystem::path p(journal_path_);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  if (std::filesystem::exists(p, ec)) {
    auto reopened = Session::reopen(journal_path_);
    if (reopened) {
      session_ = std::move(*reopened);
      const std::size_t n = session_.observations().size();
      const std::string base = showRecording(state);
      if (!session_.recoveryNote().empty())  // damaged lines skipped, the original kept
        state.say(session_.recoveryNote() + " Reopened with " + std::to_string(n) +
                      " captured pose" + (n == 1 ? "" : "s") + base + ".",
                  20.0);
      else if (n > 0 || !base.empty())
        state.say("Reopened the last session with " + std::to_string(n) + " captured pose" +
                      (n == 1 ? "" : "s") + base + " (" + journal_path_ + ")",
                  10.0);
    } else {
      const std::string kept = journal_path_ + ".unreadable-" + nowStamp();
      std::filesystem::rename(p, kept, ec);
      state.say("The last session file could not be read (" + reopened.error().message +
                    "); it is kept as " + kept + " and a new session starts",
                15.0);
    }
  }
  if (session_.snapshot().journal_path.empty()) startJournal(state);
}

bool SessionKeeper::wouldSetAside(const SensorIdentity& device) const {
  return !session_.observations().empty() && !sameDevice(session_.device(), device);
}

std::string SessionKeeper::setAside() {
  const std::size_t n = session_.observations().size();
  session_ = Session(session_.device(), session_.options());  // closes the journal
  if (journal_path_.empty()) return "";
  std::error_code ec;
  if (n == 0) {
    std::filesystem::remove(journal_path_, ec);
    return "";
  }
  std::string kept =
      journal_path_.substr(0, journal_path_.size() - 6) + "-" + nowStamp() + ".jsonl";
  for (int k = 2; std::filesystem::exists(kept, ec); ++k)  // two set aside in one second
    kept = journal_path_.substr(0, journal_path_.size() - 6) + "-" + nowStamp() + "-" +
           std::to_string(k) + ".jsonl";
  std::filesystem::rename(journal_path_, kept, ec);
  return ec ? journal_path_ : kept;
}

void SessionKeeper::newSession(AppState& state) {
  const std::size_t n = session_.observations().size();
  const CaptureMode mode = state.settings.auto_capture ? CaptureMode::kAuto : CaptureMode::kManual;
  const std::string kept = setAside();
  if (!journal_path_.empty()) startJournal(state);
  session_.setMode(mode);
  showRecording(state);  // none: the new session starts without the old one's recording
  state.say(n == 0 ? std::string("New session")
                   : "New session; the previous " + std::to_string(n) + " pose" +
                         (n == 1 ? " is" : "s are") + " kept in " +
                         (kept.empty() ? std::string("memory only") : kept) +
                         " (File \xe2\x86\x92 Recent sessions)",
            10.0);
}

Status SessionKeeper::openSession(const std::string& path, AppState& state) {
  // Read it first: an unreadable file changes nothing.
  auto contents = Journal::read(path);
  if (!contents) return Error{"Cannot open the session " + path + ": " + contents.error().message};
  const CaptureMode mode = state.settings.auto_capture ? CaptureMode::kAuto : CaptureMode::kManual;
  std::error_code ec;
  if (journal_path_.empty() ||
      std::filesystem::equivalent(path, journal_path_, ec)) {  // in place (no journal to move)
    auto reopened = Session::reopen(path);
    if (!reopened)
      return Error{"Cannot open the session " + path + ": " + reopened.error().message};
    session_ = std::move(*reopened);
  } else {
    const std::string kept = setAside();
    std::filesystem::rename(path, journal_path_, ec);
    if (ec) return Error{"Cannot open the session " + path + ": " + ec.message()};
    auto reopened = Session::reopen(journal_path_);
    if (!reopened) {
      std::filesystem::rename(journal_path_, path, ec);  // put it back
      startJournal(state);
      return Error{"Cannot open the session " + path + ": " + reopened.error().message};
    }
    session_ = std::move(*reopened);
    (void)kept;
  }
  session_.setMode(mode);
  const std::size_t n = session_.observations().size();
  const std::string base = showRecording(state);
  state.say((session_.recoveryNote().empty() ? std::string() : session_.recoveryNote() + " ") +
                "Opened the session of " + session_.device().name + " with " + std::to_string(n) +
                " pose" + (n == 1 ? "" : "s") + base,
            session_.recoveryNote().empty() ? 8.0 : 20.0);
  return Ok{};
}

std::vector<RecentSession> SessionKeeper::recentSessions(std::size_t limit) const {
  std::vector<RecentSession> out;
  if (journal_path_.empty()) return out;
  const std::filesystem::path journal(journal_path_);
  const std::string stem = journal.stem().string() + "-";
  std::error_code ec;
  std::vector<std::pair<std::filesystem::file_time_type, std::filesystem::path>> files;
  for (const auto& e : std::filesystem::directory_iterator(journal.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(stem, 0) != 0 || e.path().extension() != ".jsonl") continue;
    files.emplace_back(e.last_write_time(ec), e.path());
  }
  std::sort(files.begin(), files.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [time, path] : files) {
    if (out.size() >= limit) break;
    auto contents = Journal::read(path.string());
    if (!contents) continue;
    int poses = 0;
    for (const JournalEntry& e : contents->entries) {
      if (e.op == JournalOp::kCapture)
        ++poses;
      else if (e.op == JournalOp::kClear)
        poses = 0;
      else if (poses > 0)
        --poses;
    }
    const std::string name = path.filename().string();
    // session-YYYYmmdd-HHMMSS.jsonl → "YYYY-mm-dd HH:MM"
    std::string when = name.substr(stem.size(), 15);
    if (when.size() == 15)
      when = when.substr(0, 4) + "-" + when.substr(4, 2) + "-" + when.substr(6, 2) + " " +
             when.substr(9, 2) + ":" + when.substr(11, 2);
    std::string label = contents->device.name;
    if (!contents->device.serial.empty()) label += " (" + contents->device.serial + ")";
    label += " \xc2\xb7 " + std::to_string(poses) + " pose" + (poses == 1 ? "" : "s") +
             " \xc2\xb7 " + when + " UTC";
    out.push_back({path.string(), label});
  }
  return out;
}

void SessionKeeper::useDevice(const SensorIdentity& device, AppState& state) {
  if (sameDevice(session_.device(), device)) return;
  const CaptureMode mode = state.settings.auto_capture ? CaptureMode::kAuto : CaptureMode::kManual;
  const std::size_t n = session_.observations().size();
  if (n == 0 && journal_path_.empty()) {
    session_ = Session(device, optionsForDevice(session_.options(), session_.device(), device));
    session_.setMode(mode);
    showRecording(state);
    return;
  }
  // A different sensor: its poses cannot be mixed with the others. Keep the old session's
  // journal under a dated name and start a new one.
  const std::string kept = setAside();  // keeps the old device's identity and options
  session_ = Session(device, optionsForDevice(session_.options(), session_.device(), device));
  if (!journal_path_.empty()) startJournal(state);
  session_.setMode(mode);
  showRecording(state);
  if (n > 0)
    state.say("New session for " + device.name + "; the previous " + std::to_string(n) +
                  " poses are kept" + (kept.empty() ? "" : " in " + kept) +
                  " (File \xe2\x86\x92 Recent sessions)",
              12.0);
}

}  // namespace icocal::ui
