#include "ui/capture_controller.hpp"

#include <algorithm>

namespace icocal::ui {

namespace {
constexpr std::size_t kTrailLength = 40;
}

CaptureController::CaptureController(const AppOptions& options, AppState&) : options_(options) {}
CaptureController::~CaptureController() = default;

Status CaptureController::start(AppState&) {
  if (options_.demo_tour) {
    TourOptions tour;
    tour.seed = 7;
    demo_ = std::make_unique<SimulatedTour>(SimulatedSensor::adxl345(7), tour);
  }
  return Ok{};
}

void CaptureController::update(AppState& state) {
  if (!demo_ || demo_done_) return;
  Sample s;
  const InputUnits& units = demo_->sensor().units;
  for (int i = 0; i < 25; ++i) {
    if (!demo_->next(s)) {
      demo_done_ = true;
      break;
    }
    const Vec3 v = units.toG(s);
    if (i % 5 == 0) {
      trail_.push_back(v.normalized());
      if (trail_.size() > kTrailLength) trail_.pop_front();
    }
    state.sphere.live = v.normalized();
  }
  state.sphere.trail.assign(trail_.begin(), trail_.end());
}

void CaptureController::apply(AppState& state) {
  for (Action a : state.actions) {
    if (a == Action::kResetView) state.settings.camera.reset();
    if (a == Action::kQuit) state.quit = true;
  }
  state.actions.clear();
}

bool CaptureController::poll(AppState&) {
  return false;
}

bool CaptureController::streaming() const {
  return demo_ && !demo_done_;
}

bool CaptureController::demoFinished() const {
  return !demo_ || demo_done_;
}

}  // namespace icocal::ui
