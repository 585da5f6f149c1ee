#include "ui/scene/sphere_model.hpp"

namespace icocal::ui {

SphereModel sphereModelFrom(const SessionSnapshot& snapshot, std::span<const Vec3> trail) {
  SphereModel m;
  for (int i = 0; i < kTargetCount; ++i)
    m.targets[i] = snapshot.target_captured[i] ? TargetState::kCaptured : TargetState::kPending;
  for (const PoseReport& p : snapshot.poses) {
    m.observations.push_back(p.direction.normalized());
    const int t = p.observation.target;
    if (p.outlier && t >= 0 && t < kTargetCount) m.targets[t] = TargetState::kOutlier;
  }
  m.recording = snapshot.recording_directions;
  m.design = m.observations;
  m.design.insert(m.design.end(), m.recording.begin(), m.recording.end());
  m.next_target = snapshot.next_target;
  if (m.next_target && m.targets[*m.next_target] == TargetState::kPending)
    m.targets[*m.next_target] = TargetState::kNext;
  if (snapshot.has_live_direction) m.live = snapshot.live_direction.normalized();
  m.trail.assign(trail.begin(), trail.end());
  return m;
}

}  // namespace icocal::ui
