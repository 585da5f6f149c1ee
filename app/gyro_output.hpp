// The gyroscope part of `icocal calibrate`: its options, the still windows found with the
// gyroscope's turns beside them, the gyro fit on the accelerometer's gravity directions, and
// its text and JSON (docs/core.md, "Gyroscope from the turns").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/capture/gyro_turns.hpp"
#include "core/capture/stillness.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/recording.hpp"
#include "core/model/fit.hpp"
#include "core/model/gyro_fit.hpp"

namespace icocal::cli {

struct GyroArgs {
  bool skip = false;         ///< --no-gyro
  double scale = NAN;        ///< --gyro-scale: input units per °/s (NaN: the file's)
  std::vector<double> zero;  ///< --gyro-zero: the zero-rate reading, 1 or 3 values
  std::string prior = "mems";  ///< --gyro-prior mems|factory
};

/// Registers --no-gyro, --gyro-scale, --gyro-zero and --gyro-prior.
void addGyroOptions(CLI::App* cmd, GyroArgs& args);
/// Checks the options; an error message, or empty.
std::string checkGyroOptions(const GyroArgs& args);

/// What calibrate learned about the gyroscope.
struct GyroOutcome {
  bool present = false;  ///< the recording has a gyroscope and it was not skipped
  GyroUnits units;       ///< of the readings, after --gyro-scale / --gyro-zero
  GyroTrack track;
  std::optional<Result<GyroFitResult>> fit;  ///< nullopt: not fitted (no accelerometer fit)
};

/// findStillWindows over the reader, with the gyroscope's still poses and turns when the file
/// has one and `args` does not skip it (the reader must be opened with keep_gyroscope).
StillWindows findWindowsWithGyro(RecordingReader& reader, const StillnessOptions& still,
                                 const InputUnits& units, const GyroArgs& args,
                                 GyroOutcome& gyro);

/// Fits the gyroscope on the still windows' gravity directions by the accelerometer's fit.
void fitRecordingGyro(GyroOutcome& gyro, const std::vector<Observation>& windows,
                      const FitResult& accel, const FitOptions& accel_options,
                      const GyroArgs& args);

/// Puts the gyro block into a calibration file about to be written (when the gyro was fitted).
Status attachGyro(CalibrationFile& file, const GyroOutcome& gyro);

/// The gyro block, as text (nothing when there is no gyroscope).
void printGyro(const GyroOutcome& gyro);
/// JSON `gyro`: units, T (nine, row-major), b, kg, stderr {T, b}, turns, stills,
/// rms_turn_error_deg {before, after, noise}, determined_by_data (twelve), held, warnings; or
/// {error} when the fit was refused. Null when there is no gyroscope.
nlohmann::json gyroJson(const GyroOutcome& gyro);

}  // namespace icocal::cli
