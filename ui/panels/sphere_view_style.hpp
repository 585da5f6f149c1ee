// Sizes of the sphere view's markers (px at scale 1), shared with the GUI picture test.
#pragma once

namespace icocal::ui {

inline constexpr float kMarkerRadius = 12.0f;      ///< target marker on the visible side
inline constexpr float kBackMarkerRadius = 8.0f;   ///< target marker behind the sphere
inline constexpr float kBackMarkerAlpha = 0.45f;   ///< opacity of a marker behind the sphere
inline constexpr float kLiveMarkerRadius = 17.0f;  ///< ring of the live gravity direction

}  // namespace icocal::ui
