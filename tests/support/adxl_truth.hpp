// The true calibration the fit and verdict tests recover: an ADXL345-sized sensor.
#pragma once

#include "core/model/model.hpp"

namespace icocal::test_support {

/// Sensitivities a few % off, ±1 % cross-axis, offsets of 100–200 mg.
inline Calibration adxlTruth() {
  Calibration c;
  c.S << 1.04, 0.008, -0.006,  //
      0.008, 0.97, 0.009,      //
      -0.006, 0.009, 1.02;
  c.O << 0.12, -0.09, 0.21;
  return c;
}

}  // namespace icocal::test_support
