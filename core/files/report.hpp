// A printable, self-contained HTML report of a calibration file for a clinician: device, date,
// verdict with its reasons, the parameters with standard errors and units, the pose coverage on
// the sphere and the residual per pose as inline SVG. No external resources: it opens offline
// and prints (or saves as PDF) from any browser.
#pragma once

#include <string>

#include "core/capture/session.hpp"
#include "core/files/calibration_file.hpp"

namespace icocal {

/// The verdict on a stored calibration, by the same thresholds as a capture session
/// (D-efficiency, RMS of the residuals, standard error of each parameter; docs/capture.md).
/// Outliers are not judged: the file does not keep leave-one-out fits.
Verdict judgeCalibration(const CalibrationFile& file, const VerdictThresholds& thresholds = {});

/// What a clinical record needs beside the figures: who calibrated, which device (the asset
/// number of the clinic's inventory), and notes. Empty fields are printed as blank lines to
/// fill in by hand; the report always ends with a signature line.
struct ReportRecord {
  std::string operator_name;
  std::string asset;
  std::string notes;
};

/// The report page: at most two A4 pages. `source_name` (the file name, shown on the page)
/// may be empty.
std::string calibrationReportHtml(const CalibrationFile& file, const std::string& source_name = "",
                                  const VerdictThresholds& thresholds = {},
                                  const ReportRecord& record = {});

}  // namespace icocal
