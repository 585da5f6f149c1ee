// The parts of the calibration report (core/files/report.hpp) that are not page sections:
// text helpers and the two inline SVG figures (pose coverage on the sphere, residual per pose).
#pragma once

#include <string>
#include <vector>

#include "core/files/calibration_file.hpp"

namespace icocal::report {

/// printf into a std::string (at most 511 characters).
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
/// Text for HTML content and attribute values.
std::string esc(const std::string& s);
/// "T3" for target index 2, "free" for a free pose.
std::string targetLabel(int target);
/// RMS of the fit's residuals (mg), NaN without residuals.
double residualRmsMg(const FitResult& fit);
/// Colour of a pose by its residual against the RMS limit.
const char* residualColour(double residual_mg, double limit_mg);
/// Indices of the file's poses ordered by target number (free poses last, in capture order):
/// the one order the report lists them in.
std::vector<std::size_t> byTarget(const CalibrationFile& f);
/// Pose coverage: both hemispheres seen from +z, targets as rings, poses as dots.
std::string coverageSvg(const CalibrationFile& f, double limit_mg);
/// Residual |A| − 1 g per pose as bars, with the RMS limit as dashed lines.
std::string residualSvg(const CalibrationFile& f, double limit_mg);

}  // namespace icocal::report
