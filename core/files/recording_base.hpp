// A free-living recording as the base of a desk calibration: its still bouts (temperature-
// corrected to the recording's T0) join the desk poses in one fit, and the desk top-up says
// which icosahedron targets the bouts still need. The app's File → Start from a recording and
// `icocal calibrate --prior` both start here, from a recording (autocalibrated on the way) or
// from an autocal result file (`icocal autocal --out`), and write the same calibration file.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/capture/session.hpp"
#include "core/files/autocal_run.hpp"
#include "core/files/calibration_file.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// What a recording gave: the base and what to tell the person.
struct RecordingOutcome {
  RecordingBase base;
  std::string serial;   ///< the recording's device serial, when its file says
  std::string summary;  ///< "knee.cwa: 212 still bouts over 71.2 h, D-efficiency 83 %"
  std::vector<std::string> warnings;  ///< the free-living verdict's reasons when it failed
};

/// One line on a base for people: "knee.cwa: 212 still bouts over 71.2 h, D-efficiency 83 %;
/// desk top-up: targets 1, 4".
std::string recordingBaseSummary(const RecordingBase& base);

/// The base from a finished autocal report; an error when it has no fit.
Result<RecordingOutcome> outcomeFromReport(const AutocalReport& report);
/// The base from an autocal result file; an error when it is not one.
Result<RecordingOutcome> outcomeFromCalibrationFile(const CalibrationFile& file,
                                                    const std::string& path);

/// The base from `path`: an autocal result (*.json) read as it is, or a recording that is
/// autocalibrated first, with `progress` called as in AutocalRunOptions (false cancels).
Result<RecordingOutcome> readRecordingBase(const std::string& path,
                                           const std::function<bool(double)>& progress = {});

/// The calibration file of a fit of combinedObservations(base, desk) (the order of
/// fit.residuals_g): every observation as it was read (the temperature correction undone,
/// the recording's temperature term in the file, which gives the same residuals), and both
/// sources, the desk one named `desk_input`.
Result<CalibrationFile> makeCombinedCalibrationFile(const SensorIdentity& sensor,
                                                    const FitResult& fit, const RecordingBase& base,
                                                    std::span<const Observation> desk,
                                                    const std::string& desk_input);

}  // namespace icocal
