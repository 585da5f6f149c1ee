// Export panel: file name defaulting to device, serial and date; calibration file, C header
// or the observations as CSV; Save. Below: load a calibration and read the live calibrated
// |a| to verify it (1.000 g when still, in any orientation).
#include <cmath>
#include <cstdio>
#include <string>

#include <imgui.h>

#include "core/files/calibration_file.hpp"
#include "ui/control/app_state.hpp"
#include "ui/control/plain_errors.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"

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
    case ExportFormat::kReport:
      return "_report.html";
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
    chooseFormat(state);
    saveRow(state);
    deviceWrite(state);
    heading("Verify a calibration");
    if (state.verify_path_revision != verify_revision_) {  // pre-filled with the file just saved
      verify_revision_ = state.verify_path_revision;
      std::snprintf(load_path_, sizeof load_path_, "%s", state.verify_path.c_str());
    }
    if (state.loaded)
      liveCheck(state);
    else
      verifyLoad(state);
  }

  // The format, the report's fields, and the path that follows the format until edited.
  void chooseFormat(AppState& state) {
    int format = static_cast<int>(format_);
    bool changed_format = ImGui::RadioButton("Calibration file", &format, 0);
    sameLineIfFits("C header");
    changed_format |= ImGui::RadioButton("C header", &format, 1);
    sameLineIfFits("Poses CSV");
    changed_format |= ImGui::RadioButton("Poses CSV", &format, 2);
    sameLineIfFits("Report");
    changed_format |= ImGui::RadioButton("Report", &format, 3);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("A printable page (HTML, two A4 pages) for the clinical record");
    format_ = static_cast<ExportFormat>(format);
    if (format_ == ExportFormat::kReport) recordFields(state);
    if (state.chosen_path_revision != chosen_revision_) {  // the file dialog chose a path
      chosen_revision_ = state.chosen_path_revision;
      std::snprintf(path_, sizeof path_, "%s", state.chosen_path.c_str());
      edited_ = true;
    }
    if (changed_format || !edited_ || path_[0] == '\0') {
      const std::string stem = state.export_directory.empty()
                                   ? state.default_export_stem
                                   : state.export_directory + "/" + state.default_export_stem;
      if (!edited_ || changed_format) {
        std::snprintf(path_, sizeof path_, "%s%s", stem.c_str(), extensionOf(format_));
        edited_ = false;
      }
    }
  }

  // The path, Save and Browse, and what the last save did.
  void saveRow(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    const float sc = state.scale;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::InputText("##path", path_, sizeof path_)) edited_ = true;
    probeItem(state.probes, "export_path");
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", path_);
    state.export_path = path_;
    state.export_format = format_;
    ImGui::BeginDisabled(!s.fit);
    if (ImGui::Button("Save", ImVec2(80 * sc, 0)))
      state.request(Action::kExport, path_, static_cast<int>(format_));
    probeItem(state.probes, "export_save");
    ImGui::SameLine();
    if (ImGui::Button("Browse\xe2\x80\xa6"))
      state.request(Action::kBrowseExport, path_, static_cast<int>(format_));
    probeItem(state.probes, "export_browse");
    ImGui::EndDisabled();
    ImGui::SameLine();
    const bool saved_here = state.export_ok && state.last_saved_path == std::string(path_);
    if (!s.fit)
      ImGui::TextColored(kDim, "after 9 poses");
    else if (saved_here)
      ImGui::TextColored(kGood, "saved");
    else if (!state.export_message.empty() && !state.export_ok)
      ImGui::TextColored(kBad, "failed");
    ImGui::PushTextWrapPos(0);
    if (!state.export_message.empty() && !state.export_ok) {
      ImGui::TextColored(kBad, "%s", plainError(state.export_message).c_str());
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", state.export_message.c_str());
    } else if (saved_here) {
      ImGui::TextColored(kDim, "%s", state.last_saved_path.c_str());
      ImGui::PopTextWrapPos();
      if (ImGui::SmallButton("Open folder")) {
        std::string folder = state.last_saved_path;
        if (const auto slash = folder.rfind('/'); slash != std::string::npos) folder.resize(slash);
        state.request(Action::kOpenFolder, folder);
      }
      ImGui::PushTextWrapPos(0);
    }
    ImGui::PopTextWrapPos();
  }

  // The file to verify, pre-filled with the one just saved.
  // The file to verify (Load, Browse) and why the last one could not be loaded.
  void verifyLoad(AppState& state) {
    const float buttons =
        ImGui::CalcTextSize("Load").x + ImGui::CalcTextSize("Browse\xe2\x80\xa6").x +
        4 * ImGui::GetStyle().FramePadding.x + 2 * ImGui::GetStyle().ItemSpacing.x + 2.0f;
    ImGui::SetNextItemWidth(-buttons);
    const bool enter =
        ImGui::InputTextWithHint("##load", "file.icocal.json", load_path_, sizeof load_path_,
                                 ImGuiInputTextFlags_EnterReturnsTrue);
    if (ImGui::IsItemHovered() && load_path_[0]) ImGui::SetTooltip("%s", load_path_);
    ImGui::SameLine();
    if (ImGui::Button("Load") || enter) state.request(Action::kLoadCalibration, load_path_);
    probeItem(state.probes, "verify_load");
    ImGui::SameLine();
    if (ImGui::Button("Browse\xe2\x80\xa6##load")) state.request(Action::kBrowseLoad, load_path_);
    ImGui::PushTextWrapPos(0);
    if (!state.load_message.empty()) {
      ImGui::TextColored(kBad, "%s", plainError(state.load_message).c_str());
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", state.load_message.c_str());
    } else {
      ImGui::TextColored(kDim, "Loads a saved calibration and shows the live |a|.");
    }
    ImGui::PopTextWrapPos();
  }

  // The loaded calibration's live |a|.
  static void liveCheck(AppState& state) {
    const LoadedCalibration& l = *state.loaded;
    ImGui::TextColored(kDim, "%s", l.file.sensor.name.c_str());
    ImGui::SameLine();
    if (ImGui::SmallButton("Unload")) state.request(Action::kUnloadCalibration);
    const bool live = state.device.connected && state.device.status == "streaming";
    ImGui::PushFont(largeFont());
    if (std::isfinite(l.live_norm_g) && live) {
      const double err_mg = (l.live_norm_g - 1.0) * 1e3;
      ImGui::TextColored(std::abs(err_mg) < 10 ? kGood : kWarn, "|a| = %.4f g", l.live_norm_g);
    } else {
      ImGui::TextColored(kDim, "|a| = \xe2\x80\x94");
    }
    ImGui::PopFont();
    ImGui::PushTextWrapPos(0);
    if (!live)
      ImGui::TextColored(kDim, "No sensor is streaming: connect it to check the calibration.");
    else if (std::isfinite(l.live_norm_g))
      ImGui::TextColored(kDim, "%+.1f mg from 1 g (uncalibrated %.4f g; 1 mg = 0.001 g)",
                         (l.live_norm_g - 1.0) * 1e3, l.live_uncalibrated_g);
    ImGui::PopTextWrapPos();
  }

  // Write to device: an Axivity keeps the calibration in its metadata (icocal send's path).
  static void deviceWrite(AppState& state) {
    const DeviceWriteView& w = state.device_write;
    const bool axivity = state.device.connected && state.device.spec.rfind("axivity:", 0) == 0;
    if (!axivity && !w.running && w.message.empty()) return;
    ImGui::BeginDisabled(!axivity || !state.snapshot.fit || w.running);
    if (ImGui::Button("Write to device")) state.request(Action::kWriteToDevice, state.device.spec);
    ImGui::EndDisabled();
    probeItem(state.probes, "export_write_device");
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip(
          "Put this calibration in the Axivity's metadata (one key, _icocal; the "
          "other keys stay); its next recording carries it");
    ImGui::PushTextWrapPos(0);
    if (w.running) {
      ImGui::SameLine();
      ImGui::TextColored(kDim, "writing and reading back\xe2\x80\xa6");
    } else if (!w.message.empty()) {
      ImGui::TextColored(w.ok ? kGood : kBad, "%s", w.message.c_str());
      probeItem(state.probes, "export_write_device_message");
    }
    ImGui::PopTextWrapPos();
  }

  void recordFields(AppState& state) {
    const float label_w = ImGui::CalcTextSize("Asset no.").x + ImGui::GetStyle().ItemSpacing.x * 2;
    auto field = [&](const char* label, const char* id, char* buffer, std::size_t size,
                     std::string& value, const char* hint) {
      ImGui::AlignTextToFramePadding();
      ImGui::TextColored(kDim, "%s", label);
      ImGui::SameLine(label_w);
      ImGui::SetNextItemWidth(-1);
      if (ImGui::InputTextWithHint(id, hint, buffer, size)) value = buffer;
    };
    field("Operator", "##operator", operator_, sizeof operator_, state.report_record.operator_name,
          "who calibrated");
    field("Asset no.", "##asset", asset_, sizeof asset_, state.report_record.asset,
          "the device's inventory number");
    field("Notes", "##notes", notes_, sizeof notes_, state.report_record.notes, "optional");
  }

  static void sameLineIfFits(const char* next_label) {
    const float need = ImGui::CalcTextSize(next_label).x + ImGui::GetFrameHeight() +
                       2 * ImGui::GetStyle().ItemSpacing.x;
    const float right = ImGui::GetWindowContentRegionMax().x + ImGui::GetWindowPos().x;
    ImGui::SameLine();
    if (ImGui::GetCursorScreenPos().x + need > right) ImGui::NewLine();
  }

  ExportFormat format_ = ExportFormat::kCalibrationFile;
  char path_[512] = "";
  bool edited_ = false;
  char load_path_[512] = "";
  std::uint64_t chosen_revision_ = 0;
  char operator_[128] = "";
  char asset_[64] = "";
  char notes_[256] = "";
  std::uint64_t verify_revision_ = 0;
};

}  // namespace

std::unique_ptr<Panel> makeExportPanel() {
  return std::make_unique<ExportPanel>();
}

}  // namespace icocal::ui
