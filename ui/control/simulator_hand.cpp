#include "ui/control/simulator_hand.hpp"

// The simulator's controls are an interface of device/ with no code to link: a build without
// devices compiles them and never has a simulator to pass.
#include "device/source.hpp"

namespace icocal::ui {

void SimulatorHand::reset() {
  hand_ = HeldSensor{};
  touring_ = false;
  dragging_ = false;
}

void SimulatorHand::move(SimulatorControl* sim, AppState& state) {
  HandInput& in = state.hand;
  in.held = sim != nullptr && !touring_;
  in.touring = sim != nullptr && touring_;
  if (!sim) {
    in.turns.clear();
    dragging_ = false;
    return;
  }
  if ((in.drag_active || !in.turns.empty()) && touring_) {
    hand_.setHand(sim->orientation());  // take it over from the tour where it is
    touring_ = false;
    in.held = true;
    in.touring = false;
    state.say("You hold the sensor: the demo tour stopped", 4.0);
  }
  if (in.drag_active && (in.drag_begin || !dragging_)) {
    press_pose_ = hand_.hand();
    dragging_ = true;
  }
  if (in.drag_active) {
    // From the pose at the press, so the result depends only on where the pointer is.
    hand_.setHand(press_pose_);
    hand_.turn(arcballRotation(in.press, in.now, in.centre, in.radius, in.world_to_camera));
  } else {
    dragging_ = false;
  }
  for (const auto& [key, step] : in.turns) hand_.turn(keyTurn(key, step, in.world_to_camera));
  in.turns.clear();
  if (!touring_) sim->setOrientation(hand_.at(state.time_s));
  in.pose = touring_ ? sim->orientation() : hand_.hand();
}

void SimulatorHand::playTour(SimulatorControl& sim, AppState& state) {
  TourOptions tour;
  tour.endless = true;
  tour.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
  sim.playTour(tour);
  touring_ = true;
  state.say("Demo: the simulator tours the 12 targets by itself (drag it to take over)", 6.0);
}

void SimulatorHand::hold(SimulatorControl& sim, AppState& state) {
  if (!touring_) return;
  hand_.setHand(sim.orientation());
  touring_ = false;
  state.say("You hold the sensor: drag it, or turn it with the arrow keys", 6.0);
}

}  // namespace icocal::ui
