// Capture panel: progress n/12, the stillness gauge filling toward a capture and the reason
// when not still, the angle to the next target, Capture [Space], auto-capture, Undo
// [Backspace], and the list of poses with retake and clear.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"
#include "ui/scene/geometry.hpp"

namespace icocal::ui {

namespace {

class CapturePanel final : public Panel {
 public:
  const char* title() const override { return "Capture"; }

  void draw(AppState& state) override {
    if (beginPanel(title(), state.layout.capture_panel)) contents(state);
    endPanel();
  }

 private:
  void contents(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    progress(s, state);
    stillnessGauge(s, state);
    nextPose(s);
    controls(s, state);
    poseList(s, state);
  }

  // n / 12 targets, and the poses in total.
  static void progress(const SessionSnapshot& s, const AppState& state) {
    int captured = 0;
    for (bool c : s.target_captured) captured += c ? 1 : 0;
    char text[192];
    ImGui::PushFont(largeFont());
    ImGui::Text("%d / %d", captured, kTargetCount);
    ImGui::PopFont();
    ImGui::SameLine();
    ImGui::BeginGroup();
    ImGui::TextColored(kDim, "targets captured");
    std::snprintf(text, sizeof text, "%zu pose%s in total", s.poses.size(),
                  s.poses.size() == 1 ? "" : "s");
    ImGui::TextColored(kDim, "%s", text);
    ImGui::EndGroup();
    ImGui::PushStyleColor(ImGuiCol_PlotHistogram, kGood);
    ImGui::ProgressBar(static_cast<float>(captured) / kTargetCount, ImVec2(-1, 6 * state.scale),
                       "");
    ImGui::PopStyleColor();
  }

  // The stillness gauge (greyed, with the reason, when nothing streams).
  static void stillnessGauge(const SessionSnapshot& s, const AppState& state) {
    char text[192];
    heading("Hold still");
    const std::string stale = staleReason(state.device);
    if (!stale.empty()) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kWarn, "%s", stale.c_str());
      ImGui::PopTextWrapPos();
    }
    ImGui::BeginDisabled(!stale.empty());
    const StillnessStatus& still = s.stillness;
    const bool ok = still.state == StillState::kHolding || still.state == StillState::kStill;
    if (still.state == StillState::kStill)
      std::snprintf(text, sizeof text, "still %.1f s: ready", still.run_s);
    else if (still.state == StillState::kHolding)
      std::snprintf(text, sizeof text, "holding %.1f s", still.run_s);
    else
      std::snprintf(text, sizeof text, "%s", std::string(toString(still.state)).c_str());
    ImGui::PushStyleColor(ImGuiCol_PlotHistogram, ok ? kGood : kWarn);
    ImGui::ProgressBar(static_cast<float>(still.progress), ImVec2(-1, 0), text);
    ImGui::PopStyleColor();
    if (!s.not_still_reason.empty() && !ok) {
      ImGui::TextColored(kWarn, "Not still: %s", s.not_still_reason.c_str());
    } else if (still.has_reading) {
      std::snprintf(text, sizeof text, "SD %.1f / %.1f / %.1f mg", still.window_sd_g.x() * 1e3,
                    still.window_sd_g.y() * 1e3, still.window_sd_g.z() * 1e3);
      ImGui::TextColored(kDim, "%s", text);
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "How much the reading shakes on each axis over the last second "
            "(standard deviation, in mg = thousandths of g; still below %.0f mg)",
            13.0);
    }
    ImGui::EndDisabled();
  }

  // Where to go: the next target and the angle to it.
  static void nextPose(const SessionSnapshot& s) {
    char text[192];
    heading("Next pose");
    if (s.next_target && s.has_live_direction) {
      const Vec3& target = icosahedronTargets()[*s.next_target];
      const double angle = angleBetweenDeg(s.live_direction, target);
      ImGui::PushFont(headingFont());
      ImGui::TextColored(ImVec4(0.45f, 0.82f, 1.0f, 1.0f), "Target %d", *s.next_target + 1);
      ImGui::PopFont();
      ImGui::SameLine();
      // The angle to go: how much more to turn before the pose counts as the target's.
      const bool in = angle <= s.tolerance_deg;
      if (in)
        std::snprintf(text, sizeof text, "%.1f\xc2\xb0 away: at the target, hold still", angle);
      else
        std::snprintf(text, sizeof text, "%.1f\xc2\xb0 away: turn %.1f\xc2\xb0 more", angle,
                      angle - s.tolerance_deg);
      ImGui::TextColored(in ? kGood : kDim, "%s", text);
      ImGui::TextColored(kDim, "Captured within %.0f\xc2\xb0 of a target%s", s.tolerance_deg,
                         s.live_calibrated ? "" : " (uncalibrated until 9 poses)");
    } else if (s.next_target) {
      ImGui::Text("Target %d (connect a device to see the live angle)", *s.next_target + 1);
    } else {
      ImGui::TextColored(kGood, "All 12 targets captured");
    }
    if (!s.capture_hint.empty()) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kWarn, "%s", s.capture_hint.c_str());
      ImGui::PopTextWrapPos();
    }
  }

  // Capture, Undo, auto-capture.
  static void controls(const SessionSnapshot& s, AppState& state) {
    ImGui::Spacing();
    const float w = (ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemSpacing.x) * 0.5f;
    // The key in the label when it fits, else in the tooltip (a cut label says nothing).
    const auto label = [&](const char* long_label, const char* short_label) {
      return ImGui::CalcTextSize(long_label).x + 2 * ImGui::GetStyle().FramePadding.x <= w
                 ? long_label
                 : short_label;
    };
    if (ImGui::Button(label("Capture  [Space]", "Capture"), ImVec2(w, 0)))
      state.request(Action::kCapture);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "Capture the pose you are holding at a target (Space); F captures a free pose");
    ImGui::SameLine();
    ImGui::BeginDisabled(s.poses.empty());
    if (ImGui::Button(label("Undo  [Backspace]", "Undo"), ImVec2(w, 0)))
      state.request(Action::kUndo);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("Remove the last pose (Backspace)");
    ImGui::EndDisabled();
    bool automatic = state.settings.auto_capture;
    if (ImGui::Checkbox("Auto-capture at targets  [A]", &automatic))
      state.request(Action::kSetAutoCapture, {}, automatic ? 1 : 0);
  }

  // The poses by target number, with Retake, and Clear all.
  static void poseList(const SessionSnapshot& s, AppState& state) {
    heading("Poses");
    if (s.poses.empty()) {
      ImGui::TextColored(kDim, "None yet. Hold the sensor still at the blue target.");
      return;
    }
    const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY |
                                  ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_BordersInnerH;
    const float table_h = ImGui::GetContentRegionAvail().y - ImGui::GetFrameHeightWithSpacing() - 4;
    if (ImGui::BeginTable("poses", 4, flags, ImVec2(0, std::max(table_h, 60.0f)))) {
      ImGui::TableSetupScrollFreeze(0, 1);
      ImGui::TableSetupColumn("Target", ImGuiTableColumnFlags_WidthStretch, 1.0f);
      ImGui::TableSetupColumn("Off by", ImGuiTableColumnFlags_WidthStretch, 1.0f);
      ImGui::TableSetupColumn("Residual", ImGuiTableColumnFlags_WidthStretch, 1.2f);
      ImGui::TableSetupColumn("", ImGuiTableColumnFlags_WidthFixed, 58.0f * state.scale);
      ImGui::TableHeadersRow();
      // Listed by target number (free poses last): the one numbering of the app.
      std::vector<std::size_t> order(s.poses.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const int ta = s.poses[a].observation.target, tb = s.poses[b].observation.target;
        return (ta < 0 ? 1000 : ta) < (tb < 0 ? 1000 : tb);
      });
      for (const std::size_t i : order) poseRow(s.poses[i], i, state);
      ImGui::EndTable();
    }
    if (ImGui::Button("Clear all poses")) ImGui::OpenPopup("clear?");
    if (ImGui::BeginPopup("clear?")) {
      ImGui::Text("Remove all %zu poses?", s.poses.size());
      if (ImGui::Button("Remove all")) {
        state.request(Action::kClear);
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Keep")) ImGui::CloseCurrentPopup();
      ImGui::EndPopup();
    }
  }

  // One row of the pose list: target, angle off it, residual (an outlier in red), Retake.
  static void poseRow(const PoseReport& p, std::size_t i, AppState& state) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    if (p.observation.target >= 0)
      ImGui::Text("%d", p.observation.target + 1);
    else
      ImGui::TextColored(kDim, "free");
    ImGui::TableNextColumn();
    if (std::isfinite(p.target_angle_deg))
      ImGui::Text("%.1f\xc2\xb0", p.target_angle_deg);
    else
      ImGui::TextColored(kDim, "\xe2\x80\x94");
    ImGui::TableNextColumn();
    if (std::isfinite(p.residual_mg))
      ImGui::TextColored(p.outlier ? kBad : ImVec4(0.9f, 0.91f, 0.94f, 1), "%+.1f mg%s",
                         p.residual_mg, p.outlier ? " !" : "");
    else
      ImGui::TextColored(kDim, "\xe2\x80\x94");
    if (p.outlier && ImGui::IsItemHovered())
      ImGui::SetTooltip("Outlier: the other poses predict it %.1f mg off. Retake it.",
                        p.loo_residual_mg);
    ImGui::TableNextColumn();
    if (p.observation.target >= 0) {
      ImGui::PushID(static_cast<int>(i));
      if (ImGui::SmallButton("Retake")) state.request(Action::kRetake, {}, p.observation.target);
      ImGui::PopID();
    }
  }
};

}  // namespace

std::unique_ptr<Panel> makeCapturePanel() {
  return std::make_unique<CapturePanel>();
}

}  // namespace icocal::ui
