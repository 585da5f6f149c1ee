#include "ui/scene/colour_scale.hpp"

#include <algorithm>
#include <cmath>

namespace icocal::ui {

std::uint32_t packColour(const Rgb& c, float alpha) {
  auto byte = [](float v) {
    return static_cast<std::uint32_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
  };
  return byte(c.r) | (byte(c.g) << 8) | (byte(c.b) << 16) | (byte(alpha) << 24);
}

const std::array<Rgb, ColourScale::kStopCount>& ColourScale::stops() {
  static const std::array<Rgb, kStopCount> kStops = {{
      {0.102f, 0.196f, 0.353f},  // well covered: deep blue
      {0.188f, 0.337f, 0.541f},
      {0.420f, 0.408f, 0.612f},  // violet
      {0.788f, 0.427f, 0.498f},  // rose
      {0.961f, 0.584f, 0.302f},  // amber
      {0.996f, 0.871f, 0.431f},  // largest gap: pale yellow
  }};
  return kStops;
}

Rgb ColourScale::at(float t) {
  const auto& s = stops();
  const float x = std::clamp(t, 0.0f, 1.0f) * static_cast<float>(kStopCount - 1);
  const int i = std::min(static_cast<int>(std::floor(x)), kStopCount - 2);
  const float f = x - static_cast<float>(i);
  return {s[i].r + (s[i + 1].r - s[i].r) * f, s[i].g + (s[i + 1].g - s[i].g) * f,
          s[i].b + (s[i + 1].b - s[i].b) * f};
}

Rgb targetColour(TargetState s) {
  switch (s) {
    case TargetState::kPending:
      return {0.78f, 0.80f, 0.84f};
    case TargetState::kNext:
      return {0.20f, 0.78f, 1.00f};
    case TargetState::kCaptured:
      return {0.24f, 0.86f, 0.47f};
    case TargetState::kOutlier:
      return {1.00f, 0.25f, 0.40f};
  }
  return {1.0f, 1.0f, 1.0f};
}

Rgb liveColour() {
  return {1.0f, 1.0f, 1.0f};
}

Rgb observationColour() {
  return {0.10f, 0.10f, 0.12f};
}

}  // namespace icocal::ui
