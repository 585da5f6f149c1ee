// Connects the sample stream (a device source, or the fast-forwarded demo tour) to the
// capture session on the UI thread, and turns the session's snapshot into what the views
// draw. Reader threads only fill the source's ring buffer; everything here runs per frame.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <random>

#include "core/result.hpp"
#include "core/simulator.hpp"
#include "ui/app.hpp"
#include "ui/app_state.hpp"

namespace icocal::ui {

/// The capture flow of the app.
class CaptureController {
 public:
  CaptureController(const AppOptions& options, AppState& state);
  ~CaptureController();

  /// Opens the start-up source (or the demo tour).
  Status start(AppState& state);
  /// Drains new samples into the session and refreshes state.sphere (once per frame).
  void update(AppState& state);
  /// Carries out the actions the panels and shortcuts asked for this frame.
  void apply(AppState& state);
  /// Cheap check while idle (devices plugged or unplugged); true when a redraw is needed.
  bool poll(AppState& state);
  /// Samples are arriving: the app draws continuously.
  bool streaming() const;
  /// The demo tour has visited all targets and the app has captured what it could.
  bool demoFinished() const;

 private:
  AppOptions options_;
  std::unique_ptr<SimulatedTour> demo_;
  bool demo_done_ = false;
  std::deque<Vec3> trail_;
};

}  // namespace icocal::ui
