// The calibration file `*.icocal.json` (format "icocal-calibration", version 1): a fit with the
// identity and units of its sensor and every observation it came from. Schema and example in
// docs/calibration-file.md. Doubles are written in the shortest form that reads back to the
// same bits. The reader is strict: anything missing, mistyped, non-finite or inconsistent is
// refused with a message naming the field, and nothing is half-loaded.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/sample.hpp"
#include "core/capture/sensor.hpp"
#include "core/model/fit.hpp"
#include "core/model/observation.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// Value of the "format" key.
inline constexpr const char* kCalibrationFileFormat = "icocal-calibration";
/// The file version this code writes and reads.
inline constexpr int kCalibrationFileVersion = 1;
/// Value of the "model" key: A = S (V + O) with S symmetric (model.hpp).
inline constexpr const char* kCalibrationModel = "symmetric-9";
/// Usual file name ending.
inline constexpr const char* kCalibrationFileExtension = ".icocal.json";

/// Everything a calibration file holds.
struct CalibrationFile {
  SensorIdentity sensor;  ///< identity, raw units, nominal sensitivity/zero/range, rate
  std::string created;    ///< ISO 8601 UTC, "2026-12-13T05:30:00Z"
  std::string software_version = ICOCAL_VERSION;  ///< icocal version that wrote the fit
  /// The fit: calibration, method, iterations, counts, covariance, standard errors, MSE and
  /// error before/after, chi², residuals_g (one per observation), warnings. Of `design` only
  /// d_efficiency and g_efficiency are stored.
  FitResult fit;
  /// The observations the fit used, in the order of fit.residuals_g (all finite).
  std::vector<Observation> observations;

  /// The calibration A = S (V + O).
  const Calibration& calibration() const { return fit.calibration; }
  /// Calibrated acceleration (g) of a raw sample in the sensor's units: S ((raw − zero)/k + O).
  Vec3 calibratedG(const Sample& raw) const { return fit.calibration.apply(sensor.input.toG(raw)); }
};

/// Builds a file record from a fit and the observations passed to fitCalibration, stamped with
/// the current UTC time and this software version. Observations the fit rejected (NaN/Inf) are
/// left out, the rest must match fit.residuals_g one to one; non-finite numbers in the fit are
/// refused (they could not be stored).
Result<CalibrationFile> makeCalibrationFile(const SensorIdentity& sensor, const FitResult& fit,
                                            std::span<const Observation> observations);

/// The JSON document of a record (keys in schema order).
nlohmann::ordered_json calibrationFileToJson(const CalibrationFile& file);
/// The file's text: the JSON document, indented, ending in a newline.
std::string formatCalibrationFile(const CalibrationFile& file);

/// Reads a record from a JSON document, checking every field. `source` names it in messages.
Result<CalibrationFile> calibrationFileFromJson(const nlohmann::ordered_json& doc,
                                                std::string_view source = "calibration file");
/// Parses a file's text (see calibrationFileFromJson).
Result<CalibrationFile> parseCalibrationFile(std::string_view text,
                                             std::string_view source = "calibration file");

/// Writes a record to path (through a temporary file and a rename, so an existing file is
/// replaced whole or not at all). Refuses a record the reader would refuse.
Status writeCalibrationFile(const std::string& path, const CalibrationFile& file);
/// Reads and checks a calibration file.
Result<CalibrationFile> readCalibrationFile(const std::string& path);

/// Writes text to path through a temporary file, fsync and a rename: the file is replaced whole
/// or not at all. Used for every file icocal writes besides recordings.
Status writeTextFileAtomically(const std::string& path, std::string_view text);

/// The current UTC time in a strftime format, e.g. "%Y-%m-%d" (at most 63 characters).
std::string currentUtc(const char* format);
/// The current time as ISO 8601 UTC with seconds, "2026-12-13T05:30:00Z".
std::string currentUtcIso8601();

}  // namespace icocal
