// Colours of the sphere view: the heat-map scale (shared with sphere.frag through uniforms)
// and the target-marker states.
#pragma once

#include <array>
#include <cstdint>

namespace icocal::ui {

/// An RGB colour with components in 0…1.
struct Rgb {
  float r = 0.0f;
  float g = 0.0f;
  float b = 0.0f;
};

/// Packs into ImGui's ABGR 32-bit format.
std::uint32_t packColour(const Rgb& c, float alpha = 1.0f);

/// The heat-map colour scale: dark blue where the design is good (low d or near a pose) to
/// bright amber/red where a gap is. Piecewise linear between the stops.
struct ColourScale {
  static constexpr int kStopCount = 6;
  static const std::array<Rgb, kStopCount>& stops();
  /// Colour at t in 0…1 (clamped); the same formula as colourScale() in sphere.frag.
  static Rgb at(float t);
};

/// State of one of the 12 icosahedron targets as the sphere view draws it.
enum class TargetState { kPending, kNext, kCaptured, kOutlier };

/// Marker colour of a target state.
Rgb targetColour(TargetState s);

/// Colour of the live gravity marker and its trail.
Rgb liveColour();

/// Colour of the dots of captured observations.
Rgb observationColour();

}  // namespace icocal::ui
