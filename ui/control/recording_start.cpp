#include "ui/control/recording_start.hpp"

#include <filesystem>

namespace icocal::ui {

namespace {

std::string fileName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace

RecordingStart::~RecordingStart() {
  cancel();
  if (worker_.joinable()) worker_.join();
}

Status RecordingStart::start(const std::string& path) {
  if (running()) return Error{"a recording is being read already (" + fileName(path_) + ")"};
  if (worker_.joinable()) worker_.join();
  path_ = path;
  done_ = std::make_shared<std::atomic<bool>>(false);
  cancel_ = std::make_shared<std::atomic<bool>>(false);
  progress_ = std::make_shared<std::atomic<double>>(0.0);
  auto result = std::make_shared<std::optional<Result<RecordingOutcome>>>();
  result_ = result;
  worker_ = std::thread([path, done = done_, cancel = cancel_, progress = progress_, result] {
    auto outcome = readRecordingBase(path, [cancel, progress](double f) {
      progress->store(f);
      return !cancel->load();
    });
    if (cancel->load())
      *result = Error{"cancelled: " + fileName(path) + " was not used"};
    else
      *result = std::move(outcome);
    done->store(true);
  });
  return Ok{};
}

std::optional<Result<RecordingOutcome>> RecordingStart::poll() {
  if (!worker_.joinable() || !done_->load()) return std::nullopt;
  worker_.join();
  auto answer = std::move(*result_);
  result_.reset();
  return answer;
}

void showRecordingStart(RecordingStart& recording, Session& session, AppState& state) {
  RecordingView& view = state.recording;
  if (recording.running()) {
    view.running = true;
    view.progress = recording.progress();
    view.reading = std::filesystem::path(recording.path()).filename().string();
    state.animating = true;  // the progress bar moves
    return;
  }
  auto answer = recording.poll();
  if (!answer) return;
  view.running = false;
  if (!*answer) {
    state.say(answer->error().message, 12.0);
    return;
  }
  view.summary = (*answer)->summary;
  view.warnings = (*answer)->warnings;
  session.startFromRecording(std::move((*answer)->base));
  state.say("Started from " + view.reading + ": " +
                (session.recording()->top_up_targets.empty() ? std::string("no desk pose is needed")
                                                             : "take the highlighted desk targets"),
            8.0);
}

}  // namespace icocal::ui
