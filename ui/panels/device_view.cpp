// Device view: the wearable as a 3D body with its X/Y/Z axes, oriented live from the
// measured gravity, beside a ghost of it in the next target's pose, and the live tilt
// angles θx, θy, θz against the target's (Ye & Su 2015, Table 2).
#include <cmath>
#include <cstdio>

#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/widgets.hpp"
#include "ui/render/theme.hpp"
#include "ui/scene/geometry.hpp"
#include "ui/scene/held_sensor.hpp"
#include "ui/scene/renderer.hpp"
#include "ui/scene/turn_guide.hpp"

namespace icocal::ui {

namespace {

constexpr double kBodySpacing = 1.35;  ///< live body at −x, ghost at +x (world units)
constexpr ImU32 kAxisColours[3] = {IM_COL32(240, 100, 100, 255), IM_COL32(110, 220, 115, 255),
                                   IM_COL32(110, 150, 255, 255)};

class DeviceView final : public Panel {
 public:
  explicit DeviceView(Renderer& renderer) : renderer_(renderer) {}
  const char* title() const override { return "How to hold the sensor"; }

  void draw(AppState& state) override {
    if (beginPanel(title(), state.layout.device_view,
                   ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse))
      contents(state);
    endPanel();
  }

 private:
  void contents(AppState& state) {
    const SessionSnapshot& s = state.snapshot;
    const float sc = state.scale;
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    const float table_w = std::min(250.0f * sc, avail.x * 0.42f);
    const ImVec2 size(avail.x - table_w - 8 * sc, avail.y);
    if (size.x < 32 || size.y < 32) return;
    const ImVec2 origin = ImGui::GetCursorScreenPos();

    // Nothing streams (disconnected, end of recording): no "now" body, and the table greyed.
    const std::string stale = staleReason(state.device);
    const std::optional<Vec3> live = s.has_live_direction && stale.empty()
                                         ? std::optional<Vec3>(s.live_direction)
                                         : std::nullopt;
    const std::optional<int> next = s.next_target;
    if (live) followPose(*live, state.hand);
    const DeviceScene scene = deviceScene(live ? std::optional(shown_) : std::nullopt, next);
    const ImVec2 fb = ImGui::GetIO().DisplayFramebufferScale;
    const RenderedImage image = renderer_.renderDevice(scene, static_cast<int>(size.x * fb.x),
                                                       static_cast<int>(size.y * fb.y));
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 end(origin.x + size.x, origin.y + size.y);
    state.view_blits.push_back(
        {image.framebuffer, image.width, image.height, Rect{origin.x, origin.y, size.x, size.y}});
    // The simulated sensor is held by the user: dragging the picture turns it (an arcball
    // centred on the live body), as a hand turns a real one.
    const bool holdable = state.hand.held || state.hand.touring;
    ImGui::InvisibleButton("##device_drag", size);
    probeItem(state.probes, "device_drag");
    state.hand.drag_begin = false;
    state.hand.drag_active = false;
    const glm::mat4 vp = scene.viewProjection(size.x / size.y);
    placeArcball(scene, vp, origin, size, next.has_value(), state.hand);
    if (holdable) readDrag(state);
    dl->PushClipRect(origin, end, true);

    drawCaptions(scene, vp, origin, size, next, sc);
    if (live && next) drawGuide(*next, s.tolerance_deg, holdable, state);
    if (!live)
      dl->AddText(ImGui::GetFont(), ImGui::GetFontSize(),
                  ImVec2(origin.x + 12 * sc, origin.y + 12 * sc), IM_COL32(160, 165, 175, 255),
                  stale.empty() ? "Connect a sensor to see it here" : stale.c_str(), nullptr,
                  size.x - 24 * sc);  // wrapped: a cut sentence says nothing
    if (holdable && live)
      dl->AddText(ImVec2(origin.x + 8 * sc, origin.y + 6 * sc), IM_COL32(160, 165, 175, 255),
                  state.hand.touring
                      ? "demo tour: drag the sensor to take it over"
                      : "drag the sensor to turn it \xc2\xb7 arrows, PgUp/PgDn: 5\xc2\xb0 a "
                        "press, 1\xc2\xb0 with Shift");
    dl->PopClipRect();

    // Tilt angles against the target's.
    ImGui::SameLine();
    ImGui::BeginGroup();
    ImGui::PushFont(headingFont());
    ImGui::TextUnformatted("Tilt to gravity");
    ImGui::PopFont();
    tiltTable(live, next, table_w);
    if (live && next) {
      const double angle = angleBetweenDeg(*live, icosahedronTargets()[*next]);
      ImGui::TextColored(angle <= s.tolerance_deg ? kGood : kDim, "%.1f\xc2\xb0 to target %d",
                         angle, *next + 1);
      ImGui::PushTextWrapPos(0);
      ImGui::TextColored(kDim, "%s",
                         state.hand.held
                             ? "Drag the sensor (or use the arrow keys) until it matches the blue "
                               "ghost, then let go: it is held still."
                             : "Turn the sensor until it matches the blue ghost, then hold still.");
      ImGui::PopTextWrapPos();
    }
    ImGui::EndGroup();
  }

  // The pose drawn for the live direction (body frame): the simulator's own pose in the hand,
  // as measured; for a real sensor the last pose turned by the smallest turn that matches the
  // new direction, so that the picture never swings about the vertical by itself.
  void followPose(const Vec3& live, const HandInput& hand) {
    if (hand.held || hand.touring)
      shown_ = ghostPose(hand.pose, live);
    else if (!has_shown_)
      shown_ = Eigen::Quaterniond(bodyToWorldFromGravity(live));
    else
      shown_ = ghostPose(shown_, live);
    has_shown_ = true;
  }

  // The live body (at −x when there is a target) and the target's ghost (at +x): the same body
  // turned by the smallest turn that brings gravity to the target's direction.
  static DeviceScene deviceScene(const std::optional<Eigen::Quaterniond>& live,
                                 const std::optional<int>& next) {
    DeviceScene scene;
    if (live) {
      BodyInstance b;
      b.body_to_world = live->toRotationMatrix();
      b.position = Vec3(next ? -kBodySpacing : 0.0, 0, 0);
      scene.bodies.push_back(b);
    }
    if (next) {
      const Vec3& target = icosahedronTargets()[*next];
      BodyInstance g;
      g.body_to_world =
          live ? ghostPose(*live, target).toRotationMatrix() : bodyToWorldFromGravity(target);
      g.position = Vec3(live ? kBodySpacing : 0.0, 0, 0);
      g.colour = {0.30f, 0.72f, 1.0f};
      g.alpha = 0.38f;
      scene.bodies.push_back(g);
    }
    return scene;
  }

  // The arcball: centred on the live body, with the camera the drag turns it in.
  static void placeArcball(const DeviceScene& scene, const glm::mat4& vp, ImVec2 origin,
                           ImVec2 size, bool has_target, HandInput& hand) {
    const Vec3 live_at(has_target ? -kBodySpacing : 0.0, 0, 0);
    const ScreenPoint c = projectPoint(vp, live_at, size.x, size.y);
    hand.centre = {origin.x + c.x, origin.y + c.y};
    hand.radius = 0.42 * std::min<double>(size.y, has_target ? size.x * 0.5 : size.x);
    hand.world_to_camera = lookAtRotation(Vec3(scene.eye.x, scene.eye.y, scene.eye.z),
                                          Vec3(scene.look_at.x, scene.look_at.y, scene.look_at.z));
  }

  // The practice aid: an arrow from the sensor's centre along the drag that turns it nearest
  // to the target, with the angle to go (traced as "device_guide" for the end-to-end test).
  void drawGuide(int target, double tolerance_deg, bool holdable, AppState& state) const {
    const HandInput& hand = state.hand;
    const TurnGuide g = turnGuide(shown_, icosahedronTargets()[static_cast<std::size_t>(target)],
                                  hand.centre, hand.radius, hand.world_to_camera);
    char text[160];
    std::snprintf(text, sizeof text, "target %d angle %.2f from %.1f %.1f to %.1f %.1f after %.2f",
                  target + 1, g.angle_deg, g.from.x, g.from.y, g.to.x, g.to.y, g.after_deg);
    state.texts.emplace_back("device_guide", text);
    if (g.angle_deg <= tolerance_deg) return;
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const float sc = state.scale;
    const ImVec2 a(static_cast<float>(g.from.x), static_cast<float>(g.from.y));
    const ImVec2 b(static_cast<float>(g.to.x), static_cast<float>(g.to.y));
    const float len = std::hypot(b.x - a.x, b.y - a.y);
    if (len < 4 * sc) return;
    const ImU32 colour = IM_COL32(255, 200, 80, 230);
    dl->AddLine(a, b, colour, 3.0f * sc);
    const ImVec2 u((b.x - a.x) / len, (b.y - a.y) / len);
    const float head = 12 * sc;
    dl->AddTriangleFilled(
        b, ImVec2(b.x - u.x * head - u.y * head * 0.5f, b.y - u.y * head + u.x * head * 0.5f),
        ImVec2(b.x - u.x * head + u.y * head * 0.5f, b.y - u.y * head - u.x * head * 0.5f), colour);
    std::snprintf(text, sizeof text,
                  holdable ? "%.0f\xc2\xb0 to go: drag along the arrow"
                           : "%.0f\xc2\xb0 to go: turn it as the arrow drags it",
                  g.angle_deg);
    dl->AddText(ImVec2(b.x + 8 * sc, b.y - 8 * sc), colour, text);
  }

  // The simulated sensor is held by the user: dragging the picture turns it (the arcball of
  // placeArcball), as a hand turns a real one. The drag goes to state.hand.
  static void readDrag(AppState& state) {
    HandInput& hand = state.hand;
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    hand.now = {mouse.x, mouse.y};
    if (ImGui::IsItemActivated()) {
      hand.drag_begin = true;
      const ImVec2 pressed = ImGui::GetIO().MouseClickedPos[0];  // exact, even if moved since
      hand.press = {pressed.x, pressed.y};
    }
    hand.drag_active = ImGui::IsItemActive();
    if (hand.drag_active) state.animating = true;
    if (ImGui::IsItemHovered() || hand.drag_active) ImGui::SetMouseCursor(ImGuiMouseCursor_Hand);
  }

  static void drawCaptions(const DeviceScene& scene, const glm::mat4& vp, ImVec2 origin,
                           ImVec2 size, const std::optional<int>& next, float sc) {
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 end(origin.x + size.x, origin.y + size.y);
    // Captions under each body, and the axis letters at the axis tips.
    const char* names[3] = {"X", "Y", "Z"};
    for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
      const BodyInstance& body = scene.bodies[b];
      for (int a = 0; a < 3; ++a) {
        const Vec3 tip = body.position + body.body_to_world.col(a) * (kBodyAxisLength + 0.15);
        const ScreenPoint p = projectPoint(vp, tip, size.x, size.y);
        dl->AddText(ImVec2(origin.x + p.x - 4 * sc, origin.y + p.y - 8 * sc), kAxisColours[a],
                    names[a]);
      }
      const ScreenPoint c = projectPoint(vp, body.position + Vec3(0, 0, -1.25), size.x, size.y);
      char caption[48];
      if (body.alpha < 1.0f)
        std::snprintf(caption, sizeof caption, "target %d", *next + 1);
      else
        std::snprintf(caption, sizeof caption, "now");
      const float w = ImGui::CalcTextSize(caption).x;
      dl->AddText(ImVec2(origin.x + c.x - w * 0.5f, std::min(origin.y + c.y, end.y - 20 * sc)),
                  body.alpha < 1.0f ? IM_COL32(120, 200, 255, 255) : IM_COL32(220, 224, 232, 255),
                  caption);
    }
  }

  // Tilt angles against the target's.
  static void tiltTable(const std::optional<Vec3>& live, const std::optional<int>& next,
                        float table_w) {
    const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchSame;
    if (ImGui::BeginTable("tilt", 4, flags, ImVec2(table_w, 0))) {
      ImGui::TableSetupColumn("");
      ImGui::TableSetupColumn("now");
      ImGui::TableSetupColumn(next ? "target" : "\xe2\x80\x94");
      ImGui::TableSetupColumn("\xce\x94");
      ImGui::TableHeadersRow();
      const Vec3 now_deg = live ? tiltAnglesDeg(*live) : Vec3::Constant(NAN);
      const Vec3 target_deg =
          next ? tiltAnglesDeg(icosahedronTargets()[*next]) : Vec3::Constant(NAN);
      const char* rows[3] = {"\xce\xb8x", "\xce\xb8y", "\xce\xb8z"};
      for (int a = 0; a < 3; ++a) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(kAxisColours[a]), "%s", rows[a]);
        ImGui::TableNextColumn();
        if (std::isfinite(now_deg[a]))
          ImGui::Text("%.1f\xc2\xb0", now_deg[a]);
        else
          ImGui::TextColored(kDim, "\xe2\x80\x94");
        ImGui::TableNextColumn();
        if (std::isfinite(target_deg[a]))
          ImGui::Text("%.1f\xc2\xb0", target_deg[a]);
        else
          ImGui::TextColored(kDim, "\xe2\x80\x94");
        ImGui::TableNextColumn();
        const double delta = now_deg[a] - target_deg[a];
        if (std::isfinite(delta))
          ImGui::TextColored(std::abs(delta) <= 5.0 ? kGood : kWarn, "%+.0f\xc2\xb0", delta);
        else
          ImGui::TextColored(kDim, "\xe2\x80\x94");
      }
      ImGui::EndTable();
    }
  }

  Renderer& renderer_;
  Eigen::Quaterniond shown_ = Eigen::Quaterniond::Identity();  ///< the live body's pose drawn
  bool has_shown_ = false;
};

}  // namespace

std::unique_ptr<Panel> makeDeviceView(Renderer& renderer) {
  return std::make_unique<DeviceView>(renderer);
}

}  // namespace icocal::ui
