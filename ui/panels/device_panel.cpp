// Device panel: choose a source (simulator, recordings, every HID/USB/serial device found,
// refreshed on hot-plug), connect/disconnect, status, rate, drops, and record to a file.
#include <cstdio>
#include <cstring>
#include <string>

#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"

namespace icocal::ui {

namespace {

Rgb statusColour(const std::string& status) {
  if (status == "streaming") return {0.36f, 0.86f, 0.52f};
  if (status == "open" || status == "ended") return {0.95f, 0.80f, 0.35f};
  if (status == "disconnected" || status == "failed") return {1.0f, 0.40f, 0.45f};
  return {0.55f, 0.58f, 0.65f};
}

class DevicePanel final : public Panel {
 public:
  const char* title() const override { return "Device"; }

  void draw(AppState& state) override {
    if (beginPanel(title(), state.layout.device_panel)) contents(state);
    endPanel();
  }

 private:
  void contents(AppState& state) {
    const float value_x = 96.0f * state.scale;
    sourceChooser(state, value_x);
    connectButtons(state);
    if (!status(state, value_x)) return;
    recordToFile(state);
  }

  // The sources that can be opened now, and what the chosen one says of itself.
  void sourceChooser(AppState& state, float value_x) {
    const DeviceStatusView& d = state.device;
    if (selected_.empty()) selected_ = d.spec.empty() ? state.settings.last_source : d.spec;
    std::string preview = selected_;
    for (const SourceChoice& c : state.sources)
      if (c.spec == selected_) preview = c.label;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::BeginCombo("##source", preview.c_str())) {
      for (const SourceChoice& c : state.sources) {
        const bool usable = c.note.empty();
        if (!usable) ImGui::PushStyleColor(ImGuiCol_Text, kDim);
        if (ImGui::Selectable(c.label.c_str(), c.spec == selected_)) selected_ = c.spec;
        if (!usable) ImGui::PopStyleColor();
        if (ImGui::IsItemHovered())
          ImGui::SetTooltip("%s%s%s", c.spec.c_str(), usable ? "" : "\n", c.note.c_str());
      }
      ImGui::Separator();
      ImGui::TextDisabled("Recording: type replay:FILE below");
      ImGui::EndCombo();
    }
    const SourceChoice* chosen = nullptr;
    for (const SourceChoice& c : state.sources)
      if (c.spec == selected_) chosen = &c;
    if (chosen && !chosen->details.empty()) {
      // What the device said of itself when it was listed (an Axivity), and its recording.
      for (const auto& [label, value] : chosen->details) {
        if (label.empty()) {
          ImGui::TextColored(kDim, "%s", value.c_str());
        } else {
          labelValue(label.c_str(), value.c_str(), value_x);
        }
      }
      if (!chosen->recording_path.empty() && !state.demo_tour) {
        ImGui::BeginDisabled(state.recording.running);
        if (ImGui::Button("Start from its recording"))
          state.request(Action::kStartFromRecording, chosen->recording_path);
        ImGui::EndDisabled();
        probeItem(state.probes, "device_start_from_recording");
        if (ImGui::IsItemHovered())
          ImGui::SetTooltip("Autocalibrate from %s, then take only the desk poses it misses",
                            chosen->recording_path.c_str());
      }
    }
  }

  // A typed spec, Connect / Disconnect / Switch, and the simulator's demo tour.
  void connectButtons(AppState& state) {
    const DeviceStatusView& d = state.device;
    ImGui::SetNextItemWidth(-1);
    const bool enter = ImGui::InputTextWithHint(
        "##spec", "or a spec: replay:FILE.csv, serial:/dev/ttyACM0", spec_text_, sizeof spec_text_,
        ImGuiInputTextFlags_EnterReturnsTrue);
    if (enter && spec_text_[0] != '\0') state.request(Action::kConnect, spec_text_);
    if (d.connected) {
      if (ImGui::Button("Disconnect")) state.request(Action::kDisconnect);
    } else {
      if (ImGui::Button("Connect")) {
        const std::string typed = spec_text_;
        state.request(Action::kConnect, typed.empty() ? selected_ : typed);
      }
    }
    if (d.connected && !d.spec.empty() && d.spec != selected_ && spec_text_[0] == '\0' &&
        state.sources.size() > 1) {
      ImGui::SameLine();
      if (ImGui::Button("Switch")) state.request(Action::kConnect, selected_);
    }
    if (d.is_simulator && !state.demo_tour) {
      ImGui::SameLine();
      if (state.hand.touring) {
        if (ImGui::Button("Hold it myself")) state.request(Action::kHoldSensor);
      } else if (ImGui::Button("Demo tour")) {
        state.request(Action::kRestartTour);
      }
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip("%s", state.hand.touring
                                    ? "Stop the tour and turn the simulated sensor yourself"
                                    : "The simulated sensor tours the 12 targets by itself");
    }
  }

  // Why the last Connect failed, the status, and the connected device's figures; false when
  // nothing is connected.
  static bool status(AppState& state, float value_x) {
    const DeviceStatusView& d = state.device;
    if (!state.connect_error.empty()) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kBad, "%s", state.connect_error.c_str());
      ImGui::PopTextWrapPos();
      probeItem(state.probes, "device_connect_error");
    }
    ImGui::Spacing();
    statusDot(statusColour(d.status));
    ImGui::TextUnformatted(d.connected ? d.status.c_str() : "not connected");
    if (!d.message.empty()) {
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kWarn, "%s", d.message.c_str());
      ImGui::PopTextWrapPos();
    }
    if (!d.connected) return false;
    char text[128];
    labelValue("Device", d.name.c_str(), value_x);
    std::snprintf(text, sizeof text, "%s%s%s", d.transport.c_str(),
                  d.serial.empty() ? "" : " \xc2\xb7 ", d.serial.c_str());
    labelValue("Link", text, value_x);
    std::snprintf(text, sizeof text, "%.0f Hz (nominal %.0f Hz)", d.measured_rate_hz,
                  d.nominal_rate_hz);
    labelValue("Rate", text, value_x);
    std::snprintf(text, sizeof text, "%llu received", static_cast<unsigned long long>(d.samples));
    labelValue("Samples", text, value_x);
    std::snprintf(text, sizeof text, "%llu dropped \xc2\xb7 %llu malformed",
                  static_cast<unsigned long long>(d.dropped),
                  static_cast<unsigned long long>(d.malformed));
    labelValue("Losses", text, value_x, d.dropped + d.malformed > 0 ? kWarn : kGood);

    return true;
  }

  // Record to file.
  void recordToFile(AppState& state) {
    const DeviceStatusView& d = state.device;
    char text[128];
    if (state.demo_tour) return;
    ImGui::Spacing();
    if (record_path_[0] == '\0')
      std::snprintf(record_path_, sizeof record_path_, "%s.csv", state.default_export_stem.c_str());
    if (d.recording) {
      std::snprintf(text, sizeof text, "\xe2\x97\x8f Recording %zu samples", d.recorded);
      ImGui::TextColored(kBad, "%s", text);
      ImGui::SameLine();
      if (ImGui::SmallButton("Stop")) state.request(Action::kStopRecording);
    } else {
      if (ImGui::Button("Record")) state.request(Action::kStartRecording, record_path_);
      ImGui::SameLine();
      ImGui::SetNextItemWidth(-1);
      ImGui::InputText("##record", record_path_, sizeof record_path_);
    }
  }

  std::string selected_;
  char spec_text_[256] = "";
  char record_path_[512] = "";
};

}  // namespace

std::unique_ptr<Panel> makeDevicePanel() {
  return std::make_unique<DevicePanel>();
}

}  // namespace icocal::ui
