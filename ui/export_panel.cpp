// Export panel: file name defaulting to device, serial and date; calibration file, C header
// or the observations as CSV; Save. Below: load a calibration and read the live calibrated
// |a| to verify it (1.000 g when still, in any orientation).
#include <cmath>
#include <cstdio>
#include <string>

#include <imgui.h>

#include "core/files/calibration_file.hpp"
#include "ui/app_state.hpp"
#include "ui/panels.hpp"
#include "ui/theme.hpp"
#include "ui/widgets.hpp"

namespace icocal::ui {

namespace {

const char* extensionOf(ExportFormat f) {
  switch (f) {
    case ExportFormat::kCalibrationFile:
      return kCalibrationFileExtension;
    case ExportFormat::kCHeader:
      return ".h";
    case ExportFormat::kObservationsCsv:
      return "_poses.csv";
  }
  return "";
}

class ExportPanel final : public Panel {
 public:
  const char* title() const override { return "Export"; }

  void draw(AppState& state) override {
    if (beginPanel(title(), state.layout.export_panel)) contents(state);
    endPanel();
  }

 private:
  void contents(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    int format = static_cast<int>(format_);
    bool changed_format = ImGui::RadioButton("Calibration file", &format, 0);
    ImGui::SameLine();
    changed_format |= ImGui::RadioButton("C header", &format, 1);
    ImGui::SameLine();
    changed_format |= ImGui::RadioButton("Poses CSV", &format, 2);
    format_ = static_cast<ExportFormat>(format);
    if (changed_format || !edited_ || path_[0] == '\0') {
      if (!edited_ || changed_format) {
        const std::string dir =
            state.settings.export_directory.empty() ? "" : state.settings.export_directory + "/";
        std::snprintf(path_, sizeof path_, "%s%s%s", dir.c_str(), state.default_export_stem.c_str(),
                      extensionOf(format_));
        edited_ = false;
      }
    }
    ImGui::SetNextItemWidth(-1);
    if (ImGui::InputText("##path", path_, sizeof path_)) edited_ = true;
    ImGui::BeginDisabled(!s.fit);
    if (ImGui::Button("Save", ImVec2(90 * state.scale, 0)))
      state.request(Action::kExport, path_, static_cast<int>(format_));
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (!s.fit)
      ImGui::TextColored(kDim, "after 9 poses");
    else if (!state.export_message.empty())
      ImGui::TextColored(state.export_ok ? kGood : kBad, "%s",
                         state.export_ok ? "saved" : "failed");
    if (!state.export_message.empty()) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(state.export_ok ? kDim : kBad, "%s", state.export_message.c_str());
      ImGui::PopTextWrapPos();
    }

    heading("Verify a calibration");
    if (!state.loaded) {
      ImGui::SetNextItemWidth(-70 * state.scale);
      ImGui::InputTextWithHint("##load", "file.icocal.json", load_path_, sizeof load_path_);
      ImGui::SameLine();
      if (ImGui::Button("Load", ImVec2(-1, 0))) state.request(Action::kLoadCalibration, load_path_);
      ImGui::TextColored(kDim, "Loads a saved calibration and shows the live |a|.");
      return;
    }
    const LoadedCalibration& l = *state.loaded;
    ImGui::TextColored(kDim, "%s", l.file.sensor.name.c_str());
    ImGui::SameLine();
    if (ImGui::SmallButton("Unload")) state.request(Action::kUnloadCalibration);
    ImGui::PushFont(largeFont());
    if (std::isfinite(l.live_norm_g)) {
      const double err_mg = (l.live_norm_g - 1.0) * 1e3;
      ImGui::TextColored(std::abs(err_mg) < 10 ? kGood : kWarn, "|a| = %.4f g", l.live_norm_g);
    } else {
      ImGui::TextColored(kDim, "|a| = \xe2\x80\x94");
    }
    ImGui::PopFont();
    if (std::isfinite(l.live_norm_g))
      ImGui::TextColored(kDim, "%+.1f mg from 1 g (uncalibrated %.4f g)",
                         (l.live_norm_g - 1.0) * 1e3, l.live_uncalibrated_g);
  }

  ExportFormat format_ = ExportFormat::kCalibrationFile;
  char path_[512] = "";
  bool edited_ = false;
  char load_path_[512] = "";
};

}  // namespace

std::unique_ptr<Panel> makeExportPanel() {
  return std::make_unique<ExportPanel>();
}

}  // namespace icocal::ui
