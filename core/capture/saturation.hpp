// The one saturation rule of icocal, used by the HID and USB report parser, the serial line
// reader, the stillness detector and `icocal apply`: an axis is saturated when its reading is
// within one count of full scale, |reading − zero| ≥ range·sensitivity − one count (input
// units). A signed 16-bit axis at 8192 counts/g and ±4 g reads −32768..32767: its ceiling,
// 32767 counts = 3.99988 g, is below 4 g and still a clipped reading.
#pragma once

#include <cmath>

#include "core/capture/sample.hpp"

namespace icocal {

/// One count of the input, in input units: 1 when the input is the integer output of an ADC
/// (16 units per g or more: every accelerometer's LSB is finer than 1/16 g), 0 when it is a
/// continuous unit such as g or m/s², where there is no last count to subtract.
inline double countStep(const InputUnits& units) {
  return units.sensitivity >= 16.0 ? 1.0 : 0.0;
}

/// Distance from the zero, in input units, at or beyond which an axis is saturated
/// (infinite when the range is unknown).
inline double saturationDistance(const InputUnits& units) {
  return units.range_g * units.sensitivity - countStep(units);
}

/// True when the reading of one axis (input units) is saturated.
inline bool axisSaturated(double reading, double zero, const InputUnits& units) {
  return std::abs(reading - zero) >= saturationDistance(units);
}

/// True when some axis of the sample is saturated by the rule (the sample's flag aside).
inline bool readingSaturated(const Sample& s, const InputUnits& units) {
  const double limit = saturationDistance(units);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(s.axes[static_cast<std::size_t>(i)] - units.zero[i]) >= limit) return true;
  }
  return false;
}

}  // namespace icocal
