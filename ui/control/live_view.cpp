#include "ui/control/live_view.hpp"

#include <vector>

#include "ui/desktop/settings.hpp"
#include "ui/scene/sphere_model.hpp"

namespace icocal::ui {

namespace {

constexpr double kTrailSpanS = 1.5;      ///< the trail shows the last 1.5 s of motion
constexpr double kTrailSpacingS = 0.05;  ///< one trail point per 50 ms of stream time
constexpr std::size_t kRecentRawSamples = 32;

}  // namespace

void LiveView::feed(std::span<const Sample> samples) {
  for (const Sample& s : samples) {
    recent_raw_.push_back(s);
    if (recent_raw_.size() > kRecentRawSamples) recent_raw_.pop_front();
  }
}

void LiveView::clear() {
  trail_.clear();
  recent_raw_.clear();
}

void LiveView::refresh(Session& session, AppState& state) {
  refreshGravity(state);
  state.snapshot = session.snapshot();
  const SessionSnapshot& s = state.snapshot;
  if (s.has_live_direction && s.stillness.t - trail_last_t_ >= kTrailSpacingS) {
    trail_.push_back({s.stillness.t, s.live_direction.normalized()});
    trail_last_t_ = s.stillness.t;
  }
  while (!trail_.empty() && trail_.front().first < s.stillness.t - kTrailSpanS) trail_.pop_front();
  std::vector<Vec3> trail;
  for (const auto& [t, d] : trail_) trail.push_back(d);
  state.sphere = sphereModelFrom(s, trail);
  if (s.revision != last_revision_) {
    last_revision_ = s.revision;
    ++state.design_revision;
  }
  refreshLoaded(state);
  if (!state.notice.empty() && state.time_s > state.notice_until_s) state.notice.clear();
}

void LiveView::refreshGravity(AppState& state) {
  if (gravity_known_ && state.settings.gravity == gravity_choice_) return;
  // loadSettings and the Local gravity window keep only valid choices; an invalid one would
  // leave gravity not set (and Results would say so), never a wrong number.
  gravity_choice_ = state.settings.gravity;
  gravity_known_ = true;
  auto g = gravitySettingFor(gravity_choice_);
  state.gravity = g ? *g : GravitySetting{};
}

void LiveView::refreshLoaded(AppState& state) const {
  if (!state.loaded || recent_raw_.empty()) return;
  Sample mean;
  mean.axes = {0, 0, 0};
  for (const Sample& r : recent_raw_)
    for (int c = 0; c < 3; ++c) mean.axes[c] += r.axes[c] / static_cast<double>(recent_raw_.size());
  state.loaded->live_norm_g = state.loaded->file.calibratedG(mean).norm();
  state.loaded->live_uncalibrated_g = state.loaded->file.sensor.input.toG(mean).norm();
}

}  // namespace icocal::ui
