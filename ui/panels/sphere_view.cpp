// The sphere of gravity directions: heat map (3D pass), then numbered target markers,
// observation dots, the live direction with its trail and the guide arc (2D overlays
// placed with the same OrbitCamera::project the GUI test uses), and the legend.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include <imgui.h>

#include "ui/control/app_state.hpp"
#include "ui/panels/panels.hpp"
#include "ui/panels/sphere_view_style.hpp"
#include "ui/render/overlay.hpp"
#include "ui/scene/geometry.hpp"
#include "ui/scene/renderer.hpp"

namespace icocal::ui {

namespace {

ImU32 colour(const Rgb& c, float alpha = 1.0f) {
  return packColour(c, alpha);
}

class SphereView final : public Panel {
 public:
  explicit SphereView(Renderer& renderer) : renderer_(renderer) {}
  const char* title() const override { return "Sphere of gravity directions"; }

  void draw(AppState& state) override {
    const Rect& r = state.layout.sphere_view;
    ImGui::SetNextWindowPos(ImVec2(r.x, r.y));
    ImGui::SetNextWindowSize(ImVec2(r.w, r.h));
    ImGui::SetNextWindowBgAlpha(0.0f);
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
    const ImGuiWindowFlags flags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                   ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoScrollbar |
                                   ImGuiWindowFlags_NoScrollWithMouse |
                                   ImGuiWindowFlags_NoBringToFrontOnFocus;
    if (ImGui::Begin(title(), nullptr, flags)) drawContents(state);
    ImGui::End();
    ImGui::PopStyleVar();
  }

 private:
  void drawContents(AppState& state) {
    const ImVec2 origin = ImGui::GetCursorScreenPos();
    const ImVec2 size = ImGui::GetContentRegionAvail();
    if (size.x < 16 || size.y < 16) return;
    OrbitCamera& camera = state.settings.camera;

    ImGui::InvisibleButton("sphere-canvas", size);
    const ImGuiIO& io = ImGui::GetIO();
    if (ImGui::IsItemActive() && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      camera.orbit(io.MouseDelta.x, io.MouseDelta.y);
      state.animating = true;
    }
    if (ImGui::IsItemHovered() && io.MouseWheel != 0) camera.zoom(io.MouseWheel);
    if (ImGui::IsItemHovered() && ImGui::IsMouseDoubleClicked(0)) camera.reset();

    auto project = [&](const Vec3& p) {
      ScreenPoint s = camera.project(p, size.x, size.y);
      s.x += origin.x;
      s.y += origin.y;
      return s;
    };
    const float scale = state.scale;
    const SphereModel& m = state.sphere;

    std::array<ScreenPoint, kTargetCount> marker_at;
    for (int i = 0; i < kTargetCount; ++i) marker_at[i] = project(icosahedronTargets()[i]);

    // What changes only with the captures or the camera goes into the image.
    ImDrawList* baked = overlay_.begin(origin, size);
    drawAxisLabels(baked, project, scale);
    drawObservations(baked, m, project, scale);
    // The 12 targets: back ones first (smaller, translucent), then the front ones.
    for (int pass = 0; pass < 2; ++pass) {
      for (int i = 0; i < kTargetCount; ++i) {
        const ScreenPoint& s = marker_at[i];
        if (s.in_front != (pass == 1)) continue;
        drawTargetMarker(baked, ImVec2(s.x, s.y), i, m.targets[i], s.in_front, scale);
      }
    }
    drawLegend(baked, state, origin, size);

    SphereScene scene;
    scene.heat = state.heatMap();
    scene.heat_revision = state.heat_revision;
    scene.overlay = &overlay_;
    const ImVec2 fb_scale = io.DisplayFramebufferScale;
    scene.overlay_scale = fb_scale.x;
    const int px_w = static_cast<int>(size.x * fb_scale.x),
              px_h = static_cast<int>(size.y * fb_scale.y);
    const RenderedImage image = renderer_.renderSphere(scene, camera, px_w, px_h);

    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 end(origin.x + size.x, origin.y + size.y);
    state.view_blits.push_back(
        {image.framebuffer, image.width, image.height, Rect{origin.x, origin.y, size.x, size.y}});
    state.sphere_image_rect = Rect{origin.x, origin.y, size.x, size.y};
    dl->PushClipRect(origin, end, true);

    drawLive(dl, m, marker_at, project, camera, scale);

    // Reset button and hint, top right.
    dl->PopClipRect();
    drawHint(dl, state, origin, end, scale);
    if (camera.moved()) {
      ImGui::SetCursorScreenPos(ImVec2(end.x - 96 * scale, origin.y + 30 * scale));
      if (ImGui::SmallButton("Reset view")) state.request(Action::kResetView);
    }
  }

  // The live direction, drawn over the image every frame: the guide arc to the next target
  // (stopping at its marker, so the number stays readable), the trail, and the ring, which
  // encloses a target when the sensor is held there.
  template <typename Project>
  static void drawLive(ImDrawList* dl, const SphereModel& m,
                       const std::array<ScreenPoint, kTargetCount>& marker_at,
                       const Project& project, const OrbitCamera& camera, float scale) {
    if (m.live && m.next_target) {
      const Vec3& target = icosahedronTargets()[*m.next_target];
      const ScreenPoint& t = marker_at[*m.next_target];
      const float keep_out = (kMarkerRadius + 6.0f) * scale;
      const auto arc = greatCircleArc(*m.live, target, 48);
      for (std::size_t i = 0; i + 1 < arc.size(); i += 2) {  // dashed
        const ScreenPoint a = project(arc[i] * 1.01), b = project(arc[i + 1] * 1.01);
        if (std::hypot(b.x - t.x, b.y - t.y) < keep_out) break;
        const bool front = camera.facesCamera(arc[i]);
        dl->AddLine(ImVec2(a.x, a.y), ImVec2(b.x, b.y),
                    colour(targetColour(TargetState::kNext), front ? 0.95f : 0.35f), 2.0f * scale);
      }
    }
    if (m.live) {
      std::vector<ImVec2> points;
      for (const Vec3& d : m.trail) {
        const ScreenPoint s = project(d);
        points.emplace_back(s.x, s.y);
      }
      for (std::size_t i = 1; i < points.size(); ++i) {
        const float age = static_cast<float>(i) / static_cast<float>(points.size());
        dl->AddLine(points[i - 1], points[i], colour(liveColour(), 0.15f + 0.6f * age),
                    2.0f * scale);
      }
      const ScreenPoint s = project(*m.live);
      const float alpha = s.in_front ? 1.0f : 0.45f;
      dl->AddCircle(ImVec2(s.x, s.y), kLiveMarkerRadius * scale, colour({0, 0, 0}, 0.6f * alpha),
                    24, 4.5f * scale);
      dl->AddCircle(ImVec2(s.x, s.y), kLiveMarkerRadius * scale, colour(liveColour(), alpha), 24,
                    2.5f * scale);
      // The centre dot, unless it would cover a marker's number.
      bool over_marker = false;
      for (const ScreenPoint& p : marker_at) {
        over_marker =
            over_marker || (p.in_front && std::hypot(p.x - s.x, p.y - s.y) < kMarkerRadius * scale);
      }
      if (!over_marker)
        dl->AddCircleFilled(ImVec2(s.x, s.y), 2.5f * scale, colour(liveColour(), alpha));
    }
  }

  // The mouse's controls: beside the legend's title when both fit on the top line, else in the
  // bottom right corner (at 1024 × 700 they overlapped).
  static void drawHint(ImDrawList* dl, const AppState& state, ImVec2 origin, ImVec2 end,
                       float scale) {
    const char* hint = "drag: orbit   wheel: zoom   R: reset";
    const ImVec2 hint_size = ImGui::CalcTextSize(hint);
    const float title_end =
        origin.x + 10 * scale + ImGui::CalcTextSize(state.heat.title().c_str()).x + 16 * scale;
    const bool top = end.x - hint_size.x - 10 * scale >= title_end;
    dl->AddText(ImVec2(end.x - hint_size.x - 10 * scale,
                       top ? origin.y + 8 * scale : end.y - hint_size.y - 8 * scale),
                IM_COL32(200, 205, 215, 150), hint);
  }

  template <typename Project>
  static void drawAxisLabels(ImDrawList* dl, const Project& project, float scale) {
    const char* axis_names[3] = {"X", "Y", "Z"};
    const Rgb axis_colours[3] = {
        {0.95f, 0.40f, 0.40f}, {0.45f, 0.88f, 0.45f}, {0.45f, 0.62f, 1.0f}};
    for (int a = 0; a < 3; ++a) {
      Vec3 tip = Vec3::Zero();
      tip[a] = 1.55;
      const ScreenPoint s = project(tip);
      dl->AddText(ImVec2(s.x - 4 * scale, s.y - 8 * scale), colour(axis_colours[a]), axis_names[a]);
    }
  }

  /// The observations as measured, a recording's still bouts smaller and hollow under them.
  template <typename Project>
  static void drawObservations(ImDrawList* dl, const SphereModel& m, const Project& project,
                               float scale) {
    for (const Vec3& d : m.recording) {
      const ScreenPoint s = project(d);
      const float alpha = s.in_front ? 0.9f : 0.3f;
      dl->AddCircle(ImVec2(s.x, s.y), 2.2f * scale, colour({0.95f, 0.75f, 0.30f}, alpha), 8,
                    1.2f * scale);
    }
    for (const Vec3& d : m.observations) {
      const ScreenPoint s = project(d);
      const float alpha = s.in_front ? 1.0f : 0.35f;
      dl->AddCircleFilled(ImVec2(s.x, s.y), 3.2f * scale, colour(observationColour(), alpha));
      dl->AddCircle(ImVec2(s.x, s.y), 3.2f * scale, colour({1, 1, 1}, 0.8f * alpha), 12, 1.0f);
    }
  }

  static void drawTargetMarker(ImDrawList* dl, ImVec2 c, int index, TargetState s, bool front,
                               float scale) {
    const float radius = (front ? kMarkerRadius : kBackMarkerRadius) * scale;
    const float alpha = front ? 1.0f : kBackMarkerAlpha;
    if (s == TargetState::kNext && front)
      dl->AddCircle(c, radius + 5 * scale, colour(targetColour(s), 0.9f), 32, 2.5f * scale);
    else if (s == TargetState::kNext)
      dl->AddCircle(c, radius + 4 * scale, colour(targetColour(s), 0.5f), 32, 2.0f * scale);
    dl->AddCircleFilled(c, radius, colour(targetColour(s), alpha), 32);
    dl->AddCircle(c, radius, colour({0.05f, 0.05f, 0.07f}, 0.85f * alpha), 32, 1.5f * scale);
    char label[4];
    std::snprintf(label, sizeof label, "%d", index + 1);
    ImFont* font = ImGui::GetFont();
    const float font_size = ImGui::GetFontSize() * (front ? 0.85f : 0.7f);
    const ImVec2 text = font->CalcTextSizeA(font_size, 1e9f, 0.0f, label);
    dl->AddText(font, font_size, ImVec2(c.x - text.x * 0.5f, c.y - text.y * 0.5f),
                colour({0.05f, 0.06f, 0.08f}, front ? 1.0f : 0.7f), label);
  }

  // The legend sits in the corners the sphere leaves free: the title top left, a vertical
  // colour bar down the left edge, the marker states bottom left.
  void drawLegend(ImDrawList* dl, AppState& state, ImVec2 origin, ImVec2 size) {
    const float s = state.scale;
    const HeatMap& h = state.heat;
    const ImU32 text = IM_COL32(200, 203, 210, 255);
    dl->AddText(ImVec2(origin.x + 10 * s, origin.y + 8 * s), IM_COL32(225, 228, 235, 255),
                h.title().c_str());
    if (h.mode == HeatMap::Mode::kNone) {
      dl->AddText(ImVec2(origin.x + 10 * s, origin.y + 28 * s), IM_COL32(160, 165, 175, 255),
                  "Capture a pose to see coverage");
    } else {
      const float bar_w = 10 * s;
      const float top = origin.y + 36 * s;
      const float bar_h = std::min(170 * s, size.y * 0.42f);
      const float x = origin.x + 12 * s;
      constexpr int kSegments = 24;
      for (int i = 0; i < kSegments; ++i) {  // t = 1 (gap) at the top, 0 (good) at the bottom
        const float t0 = static_cast<float>(i) / kSegments,
                    t1 = static_cast<float>(i + 1) / kSegments;
        const ImU32 c0 = colour(ColourScale::at(1 - t0)), c1 = colour(ColourScale::at(1 - t1));
        dl->AddRectFilledMultiColor(ImVec2(x, top + bar_h * t0),
                                    ImVec2(x + bar_w, top + bar_h * t1), c0, c0, c1, c1);
      }
      const double ticks_d[] = {9, 18, 45, 90};
      const double ticks_a[] = {0, 30, 60, 90};
      const double* ticks = h.log_scale ? ticks_d : ticks_a;
      for (int i = 0; i < 4; ++i) {
        const float y = top + bar_h * (1 - h.normalised(ticks[i]));
        dl->AddLine(ImVec2(x + bar_w, y), ImVec2(x + bar_w + 4 * s, y), text);
        char label[16];
        std::snprintf(label, sizeof label, h.log_scale ? "%.0f" : "%.0f\xc2\xb0", ticks[i]);
        dl->AddText(ImVec2(x + bar_w + 7 * s, y - 8 * s), text, label);
      }
      dl->AddText(ImVec2(x, top + bar_h + 6 * s), IM_COL32(150, 155, 168, 255),
                  h.log_scale ? "gap \xe2\x86\x91" : "far \xe2\x86\x91");
    }
    // Marker states, two per row, bottom left.
    const struct {
      TargetState state;
      const char* name;
    } kinds[] = {{TargetState::kPending, "pending"},
                 {TargetState::kNext, "next"},
                 {TargetState::kCaptured, "captured"},
                 {TargetState::kOutlier, "outlier"}};
    for (int k = 0; k < 4; ++k) {
      const float x = origin.x + 10 * s + (k % 2) * 80 * s;
      const float y = origin.y + size.y - (k < 2 ? 44 : 24) * s;
      dl->AddCircleFilled(ImVec2(x + 5 * s, y + 8 * s), 5 * s,
                          colour(targetColour(kinds[k].state)));
      dl->AddText(ImVec2(x + 14 * s, y), text, kinds[k].name);
    }
  }

  Renderer& renderer_;
  Overlay overlay_;
};

}  // namespace

std::unique_ptr<Panel> makeSphereView(Renderer& renderer) {
  return std::make_unique<SphereView>(renderer);
}

}  // namespace icocal::ui
