// Results panel: the verdict with its reasons, D- and G-efficiency, MSE before/after (g²)
// and calibration error (mg), S and O with ± standard errors, and the residual of each pose
// as a bar chart with outliers marked. Updated at every capture (it reads the snapshot).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"

namespace icocal::ui {

namespace {

class ResultsPanel final : public Panel {
 public:
  /// The recording the session starts from, or the one being read.
  static void recording(AppState& state) {
    const RecordingView& r = state.recording;
    if (!r.running && r.summary.empty()) return;
    heading("From a recording");
    ImGui::PushTextWrapPos(0);
    if (r.running) {
      ImGui::TextColored(kDim, "Reading %s: finding the moments it lay still\xe2\x80\xa6",
                         r.reading.c_str());
      ImGui::PopTextWrapPos();
      char label[32];
      std::snprintf(label, sizeof label, "%.0f %%", r.progress * 100.0);
      ImGui::ProgressBar(static_cast<float>(r.progress), ImVec2(-90.0f * state.scale, 0), label);
      ImGui::SameLine();
      if (ImGui::Button("Cancel##recording")) state.request(Action::kCancelRecording);
      probeItem(state.probes, "recording-progress");
      return;
    }
    ImGui::TextUnformatted(r.summary.c_str());
    for (const std::string& w : r.warnings) ImGui::TextColored(kWarn, "%s", w.c_str());
    ImGui::PopTextWrapPos();
    helpMarker(
        "The recording's still moments (small rings on the sphere) are fitted together with the "
        "desk poses; the targets they already cover are not asked for. Its temperature term, "
        "when it has one, is kept in the saved calibration.");
    ImGui::SameLine();
    if (ImGui::SmallButton("Forget##recording")) state.request(Action::kForgetRecording);
    probeItem(state.probes, "recording-summary");
  }

  const char* title() const override { return "Results"; }

  void draw(AppState& state) override {
    if (beginPanel(title(), state.layout.results_panel)) contents(state);
    endPanel();
  }

 private:
  void contents(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    recording(state);
    verdict(state);
    gravityLine(state);
    if (!s.fit) {
      coverageBeforeFit(s);
      return;
    }
    quality(*s.fit, s, state);
    parameters(*s.fit, state);
    // The chart only when it has room (not at 1280 × 800 with 12 poses): its heading alone
    // would push the panel's content below its edge.
    const float heading_h = headingFont()->FontSize + 3 * ImGui::GetStyle().ItemSpacing.y;
    if (ImGui::GetContentRegionAvail().y >= heading_h + 40 * state.scale) {
      heading("Residual per target (mg)");
      residualChart(state);
    }
  }

  // Before there is a fit: the design's rank and the targets still needed.
  static void coverageBeforeFit(const SessionSnapshot& s) {
    heading("Coverage");
    ImGui::Text("Design rank %d of 9", s.rank);
    if (!s.targets_needed.empty()) {
      std::string list;
      for (int t : s.targets_needed) list += (list.empty() ? "" : ", ") + std::to_string(t + 1);
      ImGui::TextColored(kDim, "Still needed: targets %s", list.c_str());
    }
    if (!s.no_fit_reason.empty() && s.verdict.reasons.empty()) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kDim, "%s", s.no_fit_reason.c_str());
      ImGui::PopTextWrapPos();
    }
  }

  // The figures of the fit, each with what it means and what a good value is.
  static void quality(const FitResult& f, const SessionSnapshot& s, const AppState& state) {
    const float value_x = 150.0f * state.scale;
    char text[160];
    heading("Quality");
    if (f.held != kFitAll) {
      // A sub-model: the poses lie too close to the axes to determine the cross-axis terms.
      // First under Quality, where it is seen without scrolling.
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kWarn, "Model %s: cross-axis terms not calibrated: add tilted poses",
                         f.model.c_str());
      ImGui::PopTextWrapPos();
    }
    // Each figure leads with what it means for the calibration and what a good value is; the
    // precise definition follows. Figures meaningless at this pose count are not shown.
    std::snprintf(text, sizeof text, "%.1f %%", f.design.d_efficiency * 100.0);
    labelValue("Coverage", text, value_x, f.design.d_efficiency >= 0.9 ? kGood : kWarn);
    helpMarker(
        "How well the captured poses pin down the calibration, against the 12 ideal targets: "
        "95 % or more is good. Precisely: the posterior D-efficiency of the design (Ye & Su "
        "2015, eq. 28).");
    if (f.dof <= 0) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kDim,
                         "With %d poses the fit passes exactly through them, so nothing checks "
                         "it yet: capture %d more to see its error.",
                         kParameterCount, kTargetCount - kParameterCount);
      ImGui::PopTextWrapPos();
    } else {
      std::snprintf(text, sizeof text, "%.1f %%", f.design.g_efficiency * 100.0);
      labelValue("Worst direction", text, value_x);
      helpMarker(
          "How well the least-covered direction of gravity is known, against the best a "
          "12-pose design does: 100 % when no direction is poorly covered. Precisely: "
          "G-efficiency, 9 / max d(x, \xce\xbe) over the sphere.");
      std::snprintf(text, sizeof text, "%.1f \xe2\x86\x92 %.2f mg", f.error_before_mg,
                    f.error_after_mg);
      labelValue("Error of |a|", text, value_x, f.error_after_mg < 5.0 ? kGood : kWarn);
      helpMarker(
          "How far the sensor's reading of gravity is from 1 g, before and after calibration, "
          "in mg (thousandths of g): a few mg after is good. Precisely: the mean of "
          "|(|a| \xe2\x88\x92 1 g)| over the poses.");
      std::snprintf(text, sizeof text, "%.3g \xe2\x86\x92 %.3g mg\xc2\xb2", f.mse_before_g2 * 1e6,
                    f.mse_after_g2 * 1e6);
      labelValue("Squared error", text, value_x);
      helpMarker(
          "The same error squared and averaged, which weighs the worst poses more: smaller is "
          "better. Precisely: the mean squared error of |a| \xe2\x88\x92 1 g over the poses, "
          "in mg\xc2\xb2 (1 mg\xc2\xb2 = 10\xe2\x81\xbb\xe2\x81\xb6 g\xc2\xb2).");
      std::snprintf(text, sizeof text, "%.2f mg", s.residual_rms_mg);
      labelValue("Residual", text, value_x);
      helpMarker(
          "How well the poses agree with one another once calibrated: about the sensor's noise "
          "(1\xe2\x80\x93"
          "3 mg) is good. Precisely: the RMS of the residuals over the poses.");
    }
  }

  // S and O with their standard errors (hover), and the range of the standard errors.
  static void parameters(const FitResult& f, const AppState& state) {
    heading("Parameters (hover for \xc2\xb1 standard error)");
    const Calibration& c = f.calibration;
    const Params& se = f.standard_errors;
    // Params order: Sxx Sxy Sxz Syy Syz Szz Ox Oy Oz.
    const int s_index[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    const ImGuiTableFlags flags = ImGuiTableFlags_SizingStretchSame | ImGuiTableFlags_RowBg;
    ImGui::PushStyleVar(ImGuiStyleVar_CellPadding, ImVec2(4 * state.scale, 0));
    if (ImGui::BeginTable("S", 4, flags)) {
      ImGui::TableSetupColumn("", ImGuiTableColumnFlags_WidthFixed, 52 * state.scale);
      ImGui::TableSetupColumn("x");
      ImGui::TableSetupColumn("y");
      ImGui::TableSetupColumn("z");
      ImGui::TableHeadersRow();
      const char* row_names[4] = {"S x", "S y", "S z", "O mg"};
      for (int row = 0; row < 4; ++row) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextColored(kDim, "%s", row_names[row]);
        for (int col = 0; col < 3; ++col) {
          ImGui::TableNextColumn();
          const double value = row < 3 ? c.S(row, col) : c.O[col] * 1e3;
          const double error = row < 3 ? se[s_index[row][col]] : se[6 + col] * 1e3;
          ImGui::Text(row < 3 ? "%.4f" : "%+.1f", value);
          if (ImGui::IsItemHovered())
            ImGui::SetTooltip(row < 3 ? "%.6f \xc2\xb1 %.6f" : "%+.3f \xc2\xb1 %.3f mg", value,
                              error);
        }
      }
      ImGui::EndTable();
    }
    ImGui::PopStyleVar();
    double s_min = INFINITY, s_max = 0, o_min = INFINITY, o_max = 0;
    for (int k = 0; k < 6; ++k) s_min = std::min(s_min, se[k]), s_max = std::max(s_max, se[k]);
    for (int k = 6; k < 9; ++k) o_min = std::min(o_min, se[k]), o_max = std::max(o_max, se[k]);
    ImGui::TextColored(kDim, "\xc2\xb1 S %.4f\xe2\x80\x93%.4f   O %.1f\xe2\x80\x93%.1f mg", s_min,
                       s_max, o_min * 1e3, o_max * 1e3);
  }

  void verdict(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    const bool good = s.verdict.good_enough;
    const ImVec4 colour = good ? kGood : (s.fit ? kWarn : kDim);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float w = ImGui::GetContentRegionAvail().x;
    dl->AddRectFilled(p, ImVec2(p.x + 4 * state.scale, p.y + ImGui::GetFontSize() * 1.9f),
                      ImGui::GetColorU32(colour), 2.0f);
    ImGui::SetCursorScreenPos(ImVec2(p.x + 12 * state.scale, p.y));
    ImGui::PushFont(largeFont());
    const char* word = good ? "Good enough" : (s.fit ? "Not yet" : "Collecting poses");
    ImGui::TextColored(colour, "%s", word);
    std::string traced = word;
    for (const std::string& r : s.verdict.reasons) traced += " | " + r;
    state.texts.emplace_back("results_verdict", traced);
    ImGui::PopFont();
    (void)w;
    ImGui::PushTextWrapPos(0);
    const std::size_t shown = std::min<std::size_t>(s.verdict.reasons.size(), 4);
    for (std::size_t i = 0; i < shown; ++i)
      ImGui::TextColored(kDim, "\xe2\x80\xa2 %s", s.verdict.reasons[i].c_str());
    ImGui::PopTextWrapPos();
  }

  /// The local gravity the calibration is recorded under (what every file saved says), and
  /// the way to set it.
  static void gravityLine(AppState& state) {
    // One line (the panel is full at 1280 × 800 with 12 poses): the value, or that it is not
    // set; the whole line `icocal info` prints for the saved file is in the tooltip.
    const std::string text = gravitySettingText(state.gravity);
    const std::string shown = "Local gravity " + text.substr(0, text.find(" ("));
    if (ImGui::SmallButton("Set\xe2\x80\xa6##gravity")) state.show_gravity = true;
    probeItem(state.probes, "results_gravity_set");
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "Set where the sensors are calibrated: a latitude (and altitude), or a measured value "
          "in m/s\xc2\xb2.");
    ImGui::SameLine();
    ImGui::TextColored(state.gravity.set ? kDim : kWarn, "%s", shown.c_str());
    if (ImGui::IsItemHovered()) {
      ImGui::BeginTooltip();
      ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.0f);
      ImGui::Text(
          "%s.\n\nCalibrated output stays in units of local g (|a| = 1 at rest); the value is "
          "recorded in the calibration file, to convert to m/s\xc2\xb2.",
          text.c_str());
      ImGui::PopTextWrapPos();
      ImGui::EndTooltip();
    }
    state.texts.emplace_back("results_gravity_shown", shown);
    state.texts.emplace_back("results_gravity", text);
  }

  void residualChart(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    const float sc = state.scale;
    // The chart takes the room left and no more (at 1280 × 800 a minimum height pushed the
    // panel's content below its bottom edge); too little room, no chart.
    ImVec2 size(ImGui::GetContentRegionAvail().x, ImGui::GetContentRegionAvail().y - 4 * sc);
    if (size.y < 36 * sc) return;
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImGui::Dummy(size);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    dl->AddRectFilled(p, ImVec2(p.x + size.x, p.y + size.y), IM_COL32(30, 33, 40, 255), 4 * sc);
    const std::size_t n = s.poses.size();
    if (n == 0) return;
    double limit = 2.0;  // mg, the symmetric axis range
    for (const PoseReport& r : s.poses)
      if (std::isfinite(r.residual_mg)) limit = std::max(limit, std::abs(r.residual_mg) * 1.15);
    const float label_w = 44 * sc;
    const float x0 = p.x + label_w, x1 = p.x + size.x - 6 * sc;
    const float y_top = p.y + 8 * sc, y_bottom = p.y + size.y - 20 * sc;
    const float y_mid = (y_top + y_bottom) * 0.5f;
    auto y_of = [&](double mg) {
      return y_mid - static_cast<float>(mg / limit) * (y_bottom - y_top) * 0.5f;
    };
    char text[32];
    for (double tick : {limit / 1.15, 0.0, -limit / 1.15}) {
      const float y = y_of(tick);
      dl->AddLine(ImVec2(x0, y), ImVec2(x1, y), IM_COL32(70, 75, 90, tick == 0.0 ? 255 : 110));
      std::snprintf(text, sizeof text, "%+.1f", tick);
      dl->AddText(ImVec2(p.x + 4 * sc, y - 7 * sc), IM_COL32(150, 155, 168, 255), text);
    }
    const float slot = (x1 - x0) / static_cast<float>(n);
    const float bar = std::min(slot * 0.7f, 22 * sc);
    // By target number (free poses last), the one order the app and the report use.
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const int ta = s.poses[a].observation.target, tb = s.poses[b].observation.target;
      return (ta < 0 ? 1000 : ta) < (tb < 0 ? 1000 : tb);
    });
    for (std::size_t j = 0; j < n; ++j) {
      const PoseReport& r = s.poses[order[j]];
      const float cx = x0 + slot * (static_cast<float>(j) + 0.5f);
      if (std::isfinite(r.residual_mg)) {
        const float y = y_of(r.residual_mg);
        const ImU32 col = r.outlier ? packColour(targetColour(TargetState::kOutlier))
                                    : IM_COL32(82, 170, 240, 255);
        dl->AddRectFilled(ImVec2(cx - bar * 0.5f, std::min(y, y_mid)),
                          ImVec2(cx + bar * 0.5f, std::max(y, y_mid)), col, 2 * sc);
        if (r.outlier) dl->AddText(ImVec2(cx - 3 * sc, std::min(y, y_mid) - 16 * sc), col, "!");
      }
      if (r.observation.target >= 0)
        std::snprintf(text, sizeof text, "%d", r.observation.target + 1);
      else
        std::snprintf(text, sizeof text, "f");
      const float tw = ImGui::CalcTextSize(text).x;
      dl->AddText(ImVec2(cx - tw * 0.5f, y_bottom + 3 * sc), IM_COL32(170, 175, 188, 255), text);
    }
  }
};

}  // namespace

std::unique_ptr<Panel> makeResultsPanel() {
  return std::make_unique<ResultsPanel>();
}

}  // namespace icocal::ui
