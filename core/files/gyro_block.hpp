// The `gyro` block of a calibration file (docs/calibration-file.md): the gyroscope's
// calibration Ω = T (W + b(θ)) with its standard errors, what the turns determined, the units
// of the raw readings and the RMS turn error before and after. Files without it (older, or of
// an accelerometer) read as before.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/sample.hpp"
#include "core/model/gyro_fit.hpp"
#include "core/model/gyro_model.hpp"
#include "core/model/result.hpp"

namespace icocal {

struct GyroBlock {
  GyroCalibration calibration;  ///< rates in °/s
  GyroParams standard_errors = GyroParams::Zero();
  GyroParams determined_by_data = GyroParams::Zero();
  std::vector<std::string> held;  ///< terms the turns did not determine
  Vec3 kg_stderr = Vec3::Zero();
  GyroUnits units;  ///< how the raw readings map to °/s
  std::size_t stills = 0, turns = 0;
  double rms_turn_error_before_deg = 0.0, rms_turn_error_after_deg = 0.0;

  /// Calibrated rate (°/s) of a raw reading at a temperature (NaN: no temperature term).
  Vec3 calibratedDegS(const std::array<float, 3>& raw, double temperature_c = NAN) const {
    return calibration.apply(units.toDegS(raw), temperature_c);
  }
};

/// The block of a fit; refuses non-finite numbers (they could not be stored).
Result<GyroBlock> makeGyroBlock(const GyroFitResult& fit, const GyroUnits& units);
/// The block as JSON: units, input_units, per_deg_s, zero, range_dps (null: unknown), T (nine,
/// row-major), b, stderr {T, b}, kg, kg_stderr and reference_temperature_c (null without a
/// temperature term), determined_by_data (twelve), held, stills, turns, rms_turn_error_deg
/// {before, after}.
nlohmann::ordered_json gyroBlockToJson(const GyroBlock& block);
/// The block in a few lines for people (`icocal info`): T, b (and Kg) with standard errors, the
/// units, the terms not determined, the RMS turn error. Locale-free numbers.
std::string gyroBlockText(const GyroBlock& block);
/// Reads a block, checking every field; the error names it ("gyro.T has 8 elements; …").
Result<GyroBlock> gyroBlockFromJson(const nlohmann::ordered_json& j);

}  // namespace icocal
