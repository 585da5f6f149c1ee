// The simulator in the user's hand: the device view's arcball drag and the arrow keys turn it
// (ui/scene/held_sensor.hpp does the arithmetic), or it plays its demo tour by itself until the
// user takes it over. No GL or ImGui: the drag arrives as plain data in AppState::hand.
#pragma once

#include <Eigen/Geometry>

#include "ui/control/app_state.hpp"
#include "ui/scene/held_sensor.hpp"

namespace icocal {
class SimulatorControl;
}

namespace icocal::ui {

/// How the user holds the simulated sensor.
class SimulatorHand {
 public:
  /// A simulator just connected: flat on the desk, held, not touring.
  void reset();
  /// Applies this frame's drag and key turns (state.hand) to `sim`, and says in state.hand
  /// whether the simulator is held or touring. `sim` is nullptr when the source is not the
  /// simulator: the turns are dropped.
  void move(SimulatorControl* sim, AppState& state);
  /// The simulator tours the 12 targets by itself, endlessly (Action::kRestartTour).
  void playTour(SimulatorControl& sim, AppState& state);
  /// The user takes the touring simulator over where it is (Action::kHoldSensor).
  void hold(SimulatorControl& sim, AppState& state);

 private:
  HeldSensor hand_;
  Eigen::Quaterniond press_pose_ = Eigen::Quaterniond::Identity();  ///< hand at drag start
  bool dragging_ = false;
  bool touring_ = false;  ///< the simulator plays its demo tour instead of being held
};

}  // namespace icocal::ui
