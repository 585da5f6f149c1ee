// What the Export panel does: write the session's calibration (calibration file, C header or
// the poses as CSV), name it, and load a calibration file back to verify it live.
#pragma once

#include <string>

#include "core/capture/session.hpp"
#include "core/files/calibration_file.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_state.hpp"

namespace icocal::ui {

/// "device_serial_YYYY-MM-DD" from a device identity and a date, safe as a file name.
std::string defaultExportStem(const SensorIdentity& device, const std::string& date_iso);

/// The session's fit as a calibration file (with a recording's sources and temperature term)
/// under the local gravity it was made at, or why there is none yet.
Result<CalibrationFile> sessionCalibrationFile(Session& session, const GravitySetting& gravity);

/// Writes the session's fit to `path` in `format` (atomically: a temporary file renamed), under
/// state.gravity, and puts the outcome in state.export_message / export_ok.
Status exportSession(Session& session, const std::string& path, ExportFormat format,
                     AppState& state);

/// Reads a calibration file into state.loaded for the live check (state.loaded is reset when
/// it cannot be read).
Status loadCalibration(const std::string& path, AppState& state);

/// Save: the session's fit to the path typed or chosen (made absolute, its folder created), and
/// remembered as the export folder; a calibration file becomes the one to verify.
void saveSession(Session& session, const std::string& typed, ExportFormat format, AppState& state);

/// Verify: loads a calibration file for the live check, or says why it cannot in
/// state.load_message.
void verifyCalibration(const std::string& path, AppState& state);

}  // namespace icocal::ui
