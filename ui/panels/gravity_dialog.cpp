// The Local gravity window (Results → Set…, or Settings → Local gravity…): where the sensors
// are calibrated, as a latitude with an altitude or a measured value in m/s². It is checked
// with the same conversions as the CLI's --latitude/--altitude and --gravity; a value no place
// on the Earth has is refused with the reason and not applied. Applied, it goes into the
// settings (kept between runs), Results shows it, and every calibration file saved records it.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <string>

#include <imgui.h>

#include "core/model/number_text.hpp"
#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"

namespace icocal::ui {

namespace {

/// A number typed by a person: all of `text` (spaces around it allowed), with a decimal point.
Result<double> typedNumber(const char* text, const char* what, const char* example) {
  std::string s = text;
  s.erase(0, s.find_first_not_of(" \t"));
  s.erase(s.find_last_not_of(" \t") + 1);
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, v);
  if (s.empty() || ec != std::errc{} || ptr != end)
    return Error{std::string("The ") + what + " '" + s + "' is not a number: type it with a " +
                 "decimal point, e.g. " + example + "."};
  return v;
}

class GravityDialog final : public Panel {
 public:
  const char* title() const override { return "Local gravity"; }

  void draw(AppState& state) override {
    const char* id = "Local gravity##gravity_dialog";
    if (!state.show_gravity) {
      open_ = false;
      return;
    }
    if (!open_) {  // opened: the fields show what is in effect
      const GravityChoice& c = state.settings.gravity;
      mode_ = static_cast<int>(c.mode);
      std::snprintf(value_, sizeof value_, "%s", fixedText(c.g_m_s2, 5).c_str());
      std::snprintf(latitude_, sizeof latitude_, "%s", generalText(c.latitude_deg, 10).c_str());
      std::snprintf(altitude_, sizeof altitude_, "%s", generalText(c.altitude_m, 10).c_str());
      error_.clear();
      ImGui::OpenPopup(id);
      open_ = true;
    }
    const ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f),
                            ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSize(ImVec2(std::min(560 * state.scale, io.DisplaySize.x - 40), 0));
    if (!ImGui::BeginPopupModal(id, nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize)) {
      state.show_gravity = false;
      open_ = false;
      return;
    }
    explanationAndFields(state);
    const Result<GravityChoice> choice = typedChoice(state.settings.gravity);
    const Result<GravitySetting> setting =
        choice ? gravitySettingFor(*choice) : Result<GravitySetting>(choice.error());
    ImGui::PushTextWrapPos(0);
    if (!error_.empty()) {
      ImGui::TextColored(kBad, "%s", error_.c_str());
      state.texts.emplace_back("gravity_error", error_);
    } else if (setting) {
      ImGui::TextColored(kDim, "Recorded as: %s", gravitySettingText(*setting).c_str());
    } else {
      ImGui::TextColored(kWarn, "%s", setting.error().message.c_str());
    }
    ImGui::PopTextWrapPos();
    ImGui::Spacing();
    if (ImGui::Button("Apply")) {
      if (setting) {  // applied only when valid
        state.settings.gravity = *choice;
        state.say("Local gravity: " + gravitySettingText(*setting), 8.0);
        close(state);
      } else {
        error_ = "Not applied: " + setting.error().message;
      }
    }
    probeItem(state.probes, "gravity_apply");
    ImGui::SameLine();
    if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)))
      close(state);
    probeItem(state.probes, "gravity_cancel");
    ImGui::EndPopup();
  }

 private:
  // What local gravity is for, the three ways to set it, and the fields of the one chosen.
  void explanationAndFields(AppState& state) {
    ImGui::PushFont(headingFont());
    ImGui::TextUnformatted("Local gravity where the sensors are calibrated");
    ImGui::PopFont();
    ImGui::PushTextWrapPos(0);
    ImGui::TextColored(kDim,
                       "Gravity differs by up to 0.5 %% over the Earth (9.780 m/s\xc2\xb2 at the "
                       "equator, 9.832 at the poles), more than a good calibration's error. "
                       "Calibrated output stays in units of local g (|a| = 1 at rest); the value "
                       "is recorded in the file, to convert it to m/s\xc2\xb2.");
    ImGui::PopTextWrapPos();
    ImGui::Spacing();
    ImGui::RadioButton("Not set (standard g, 9.80665 m/s\xc2\xb2, assumed)", &mode_, 0);
    probeItem(state.probes, "gravity_mode_not_set");
    ImGui::RadioButton("Latitude and altitude (WGS-84 normal gravity)", &mode_, 2);
    probeItem(state.probes, "gravity_mode_latitude");
    ImGui::RadioButton("A measured value", &mode_, 1);
    probeItem(state.probes, "gravity_mode_value");
    const float label_w =
        ImGui::CalcTextSize("Altitude (m above sea level)").x + ImGui::GetStyle().ItemSpacing.x * 2;
    const auto field = [&](const char* label, const char* field_id, char* buffer, std::size_t n,
                           const char* probe) {
      ImGui::AlignTextToFramePadding();
      ImGui::TextColored(kDim, "%s", label);
      ImGui::SameLine(label_w);
      ImGui::SetNextItemWidth(-1);
      if (ImGui::InputText(field_id, buffer, n)) error_.clear();
      probeItem(state.probes, probe);
    };
    if (mode_ == 2) {
      field("Latitude (\xc2\xb0, north +)", "##gravity_latitude", latitude_, sizeof latitude_,
            "gravity_latitude");
      field("Altitude (m above sea level)", "##gravity_altitude", altitude_, sizeof altitude_,
            "gravity_altitude");
    } else if (mode_ == 1) {
      field("Gravity (m/s\xc2\xb2)", "##gravity_value", value_, sizeof value_, "gravity_value");
    }
  }

  void close(AppState& state) {
    state.show_gravity = false;
    open_ = false;
    ImGui::CloseCurrentPopup();
  }

  /// The choice as typed over `base` (the fields of the other mode are kept), or why a field
  /// is not a number.
  Result<GravityChoice> typedChoice(GravityChoice c) const {
    c.mode = static_cast<GravityChoice::Mode>(mode_);
    if (c.mode == GravityChoice::Mode::kValue) {
      auto v = typedNumber(value_, "gravity", "9.8123");
      if (!v) return v.error();
      c.g_m_s2 = *v;
    } else if (c.mode == GravityChoice::Mode::kLatitude) {
      auto lat = typedNumber(latitude_, "latitude", "51.5");
      if (!lat) return lat.error();
      auto alt = typedNumber(altitude_, "altitude", "120");
      if (!alt) return alt.error();
      c.latitude_deg = *lat;
      c.altitude_m = *alt;
    }
    return c;
  }

  bool open_ = false;
  int mode_ = 0;  // GravityChoice::Mode
  char value_[32] = "";
  char latitude_[32] = "";
  char altitude_[32] = "";
  std::string error_;  // why the last Apply was refused
};

}  // namespace

std::unique_ptr<Panel> makeGravityDialog() {
  return std::make_unique<GravityDialog>();
}

}  // namespace icocal::ui
