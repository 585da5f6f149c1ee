// Exports of a calibration file for other tools: a C header for firmware and the observations
// as CSV (docs/calibration-file.md, "Exports").
#pragma once

#include <string>
#include <string_view>

#include "core/calibration_file.hpp"
#include "core/result.hpp"

namespace icocal {

/// A C99/C++ header defining the calibration as constants, with its provenance (device, date,
/// D-efficiency, errors) in a comment:
///   PREFIX_SENSITIVITY_PER_G, PREFIX_ZERO[3], PREFIX_S[3][3], PREFIX_O[3] (float, g) and
///   `static inline void prefix_apply(const float raw[3], float a_g[3])` computing
///   a = S ((raw − zero) / sensitivity + O)   (model.hpp, Ye & Su eq. 8).
/// Floats are written with 9 significant digits, so they are the nearest float to each double.
/// `prefix` must be a C identifier of capitals, digits and '_' (assert).
std::string calibrationCHeader(const CalibrationFile& file, std::string_view prefix = "ICOCAL");

/// True when prefix is usable by calibrationCHeader ([A-Z_][A-Z0-9_]*, at most 32 chars).
bool isValidCPrefix(std::string_view prefix);

/// The observations as CSV, one row per pose, readable back by RecordingReader and `icocal fit`:
/// `#` comment lines with provenance, then the header
/// target,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,samples,t_start,t_end,temperature,
/// residual_mg — x,y,z the mean uncalibrated acceleration V (g), cov_* its covariance (g²),
/// t in s, temperature in °C (empty when unknown), residual |S(V+O)| − 1 in mg; numbers %.17g.
std::string observationsCsv(const CalibrationFile& file);

}  // namespace icocal
