#include "ui/desktop/layout.hpp"

#include <algorithm>

namespace icocal::ui {

Layout computeLayout(float width, float height, float menu_height, float scale, const Settings& s) {
  Layout l;
  const float gap = 6.0f * scale;
  l.menu_bar = {0, 0, width, menu_height};
  const float top = menu_height + gap;
  const float body_h = std::max(height - top - gap, 100.0f);
  // Side columns shrink together when the window is narrow, keeping the centre ≥ 40 %.
  float left = s.left_column * scale, right = s.right_column * scale;
  const float max_sides = 0.6f * width - 4 * gap;
  if (left + right > max_sides) {
    const float k = max_sides / (left + right);
    left *= k;
    right *= k;
  }
  const float centre_x = gap + left + gap;
  const float centre_w = std::max(width - left - right - 4 * gap, 100.0f);
  const float right_x = centre_x + centre_w + gap;

  const float device_h = std::min(302.0f * scale, body_h * 0.45f);
  l.device_panel = {gap, top, left, device_h};
  l.capture_panel = {gap, top + device_h + gap, left, body_h - device_h - gap};

  const float view_h = std::clamp(s.device_view_height, 0.15f, 0.6f) * body_h;
  l.sphere_view = {centre_x, top, centre_w, body_h - view_h - gap};
  l.device_view = {centre_x, top + body_h - view_h, centre_w, view_h};

  const float results_h = body_h * 0.64f;  // Export needs room for its fields at 1280 × 800
  l.results_panel = {right_x, top, right, results_h};
  l.export_panel = {right_x, top + results_h + gap, right, body_h - results_h - gap};
  return l;
}

std::vector<Rect> uncoveredRects(const Rect& area, const std::vector<Rect>& rects) {
  std::vector<float> xs = {area.x, area.x + area.w}, ys = {area.y, area.y + area.h};
  for (const Rect& r : rects) {
    xs.insert(xs.end(), {std::clamp(r.x, area.x, area.x + area.w),
                         std::clamp(r.x + r.w, area.x, area.x + area.w)});
    ys.insert(ys.end(), {std::clamp(r.y, area.y, area.y + area.h),
                         std::clamp(r.y + r.h, area.y, area.y + area.h)});
  }
  for (std::vector<float>* v : {&xs, &ys}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  auto covered = [&](float x, float y) {
    return std::any_of(rects.begin(), rects.end(), [&](const Rect& r) {
      return x > r.x && x < r.x + r.w && y > r.y && y < r.y + r.h;
    });
  };
  std::vector<Rect> out;
  for (std::size_t j = 0; j + 1 < ys.size(); ++j) {
    bool open = false;  // extending the last rectangle of this row
    for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
      const float cx = 0.5f * (xs[i] + xs[i + 1]), cy = 0.5f * (ys[j] + ys[j + 1]);
      if (covered(cx, cy)) {
        open = false;
      } else if (open) {
        out.back().w = xs[i + 1] - out.back().x;
      } else {
        out.push_back({xs[i], ys[j], xs[i + 1] - xs[i], ys[j + 1] - ys[j]});
        open = true;
      }
    }
  }
  return out;
}

}  // namespace icocal::ui
