// "Start from a recording": the free-living calibration of a wearable's own recording
// (core/files/recording_base.hpp) runs beside the UI thread, with its progress and a cancel,
// and becomes the session's RecordingBase: the recording's still bouts, which join every fit,
// and the desk targets they leave for the person to take. An autocal result (`icocal autocal
// --out`, an .icocal.json file) starts the same way without reading the recording again.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/capture/session.hpp"
#include "core/files/recording_base.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_state.hpp"

namespace icocal::ui {

/// One recording at a time, read on a worker thread.
class RecordingStart {
 public:
  RecordingStart() = default;
  ~RecordingStart();  ///< cancels a read still running and waits for it
  RecordingStart(const RecordingStart&) = delete;
  RecordingStart& operator=(const RecordingStart&) = delete;

  /// Starts reading `path` (a recording, or an .icocal.json autocal result). Refuses while
  /// another is read.
  Status start(const std::string& path);
  bool running() const { return worker_.joinable() && !done_->load(); }
  /// The fraction read (0–1) while running.
  double progress() const { return progress_->load(); }
  const std::string& path() const { return path_; }
  /// Asks the worker to stop; poll() then answers "cancelled".
  void cancel() { cancel_->store(true); }
  /// The answer, once, when the worker has finished.
  std::optional<Result<RecordingOutcome>> poll();

 private:
  std::string path_;
  std::thread worker_;
  std::shared_ptr<std::atomic<bool>> done_ = std::make_shared<std::atomic<bool>>(false);
  std::shared_ptr<std::atomic<bool>> cancel_ = std::make_shared<std::atomic<bool>>(false);
  std::shared_ptr<std::atomic<double>> progress_ = std::make_shared<std::atomic<double>>(0.0);
  std::shared_ptr<std::optional<Result<RecordingOutcome>>> result_;
};

/// Once a frame: the read's progress into state.recording while it runs; its outcome when it
/// ends (the session starts from the recording's base, or the error is said).
void showRecordingStart(RecordingStart& recording, Session& session, AppState& state);

}  // namespace icocal::ui
