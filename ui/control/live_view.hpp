// What the views show of the live stream beyond the session's snapshot, refreshed each frame:
// the trail of recent directions on the sphere, the live |a| of a calibration being verified,
// and the local gravity from the settings.
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <utility>

#include "core/capture/session.hpp"
#include "ui/control/app_state.hpp"

namespace icocal::ui {

/// The live part of the state the views draw.
class LiveView {
 public:
  /// Keeps the last samples, for the verified calibration's live |a|.
  void feed(std::span<const Sample> samples);
  /// A new source: the trail and the recent samples are dropped.
  void clear();
  /// The snapshot, sphere model, trail, live |a|, gravity and notice into `state`.
  void refresh(Session& session, AppState& state);

 private:
  void refreshGravity(AppState& state);
  void refreshLoaded(AppState& state) const;

  std::deque<std::pair<double, Vec3>> trail_;  ///< (stream time, live direction)
  double trail_last_t_ = -1e300;
  std::deque<Sample> recent_raw_;  ///< last samples, for the loaded calibration's live |a|
  std::uint64_t last_revision_ = ~std::uint64_t{0};
  GravityChoice gravity_choice_;  ///< the settings' choice state.gravity was made from
  bool gravity_known_ = false;
};

}  // namespace icocal::ui
