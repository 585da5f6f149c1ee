// What the sphere and device views show, as plain data computed from the session snapshot
// and the live stream each frame (so the views hold no capture logic of their own).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "core/capture/session.hpp"
#include "core/model/design.hpp"
#include "ui/scene/colour_scale.hpp"

namespace icocal::ui {

/// The picture the sphere view draws.
struct SphereModel {
  std::array<TargetState, kTargetCount> targets{};  ///< pending by default
  std::vector<Vec3> observations;  ///< captured poses, unit directions (calibrated once fitted)
  std::vector<Vec3> recording;     ///< a recording's still bouts the session started from
  std::vector<Vec3> design;        ///< directions the heat map uses (poses and bouts)
  std::optional<Vec3> live;        ///< live gravity direction (unit), when streaming
  std::vector<Vec3> trail;         ///< recent live directions, oldest first
  std::optional<int> next_target;  ///< the target to go to next
};

/// Builds the sphere's picture from a snapshot and the recent live directions: a target is
/// captured when the session has it, an outlier when its pose is flagged, next when it is
/// the session's next target, pending otherwise.
SphereModel sphereModelFrom(const SessionSnapshot& snapshot, std::span<const Vec3> trail);

}  // namespace icocal::ui
