// Who a calibration belongs to: the identity and nominal units of the sensor.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "core/capture/sample.hpp"

namespace icocal {

/// Identity and nominal settings of a sensor, as the device layer reports them.
struct SensorIdentity {
  std::string name = "simulated ADXL345";
  std::string transport = "sim";  ///< sim, replay, hid, usb, serial
  std::uint16_t vid = 0;
  std::uint16_t pid = 0;
  std::string serial;
  std::string profile;           ///< device profile name, empty when none
  std::string units = "counts";  ///< what the raw axes are in
  InputUnits input;              ///< nominal sensitivity (units per g), zero and range
  double rate_hz = 100.0;        ///< output data rate
  /// White noise per axis at rate_hz (g rms), from the device profile; 0 when unknown. It
  /// sets the default stillness threshold (stillnessFor(), core/capture/stillness.hpp).
  double noise_g = 0.0;
  /// Per-pose model error (g) from the device profile (`pose_error_mg`); NaN when unknown.
  /// The session's fit and verdict use it in place of SessionOptions' default (2 mg).
  double pose_error_g = NAN;
};

}  // namespace icocal
