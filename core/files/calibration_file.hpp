// The calibration file `*.icocal.json` (format "icocal-calibration", version 1): a fit with the
// identity and units of its sensor and every observation it came from. Schema and example in
// docs/calibration-file.md. Doubles are written in the shortest form that reads back to the
// same bits. The reader is strict: anything missing, mistyped, non-finite or inconsistent is
// refused with a message naming the field, and nothing is half-loaded.
#pragma once

#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/sample.hpp"
#include "core/capture/sensor.hpp"
#include "core/files/gyro_block.hpp"
#include "core/model/fit.hpp"
#include "core/model/gravity.hpp"
#include "core/model/observation.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// Value of the "format" key.
inline constexpr const char* kCalibrationFileFormat = "icocal-calibration";
/// The file version this code writes and reads.
inline constexpr int kCalibrationFileVersion = 1;
/// Value of the "model" key with nothing held: A = S (V + O) with S symmetric (model.hpp).
/// With parameters held at their prior the key is fit.model ("offset-scale-6", …) and "held"
/// lists them.
inline constexpr const char* kCalibrationModel = "symmetric-9";
/// Usual file name ending.
inline constexpr const char* kCalibrationFileExtension = ".icocal.json";

/// The optional temperature term of A = S (V + O + K (T − T0)) (free-living autocalibration,
/// docs/autocal.md). Without it the file's model is the plain symmetric-9.
struct TemperatureTerm {
  Vec3 coefficients_g_per_c = Vec3::Zero();  ///< K (g/°C)
  double reference_c = 0.0;                  ///< T0 (°C)
  Vec3 stderr_g_per_c = Vec3::Zero();        ///< standard errors of K
};

/// Where the observations of a fit came from: a desk session or a free-living recording.
struct CalibrationSource {
  std::string kind;              ///< "desk" or "free-living"
  std::string input;             ///< the recording's path as given, or the prior calibration file's
  std::size_t observations = 0;  ///< poses or still epochs contributed
  double hours = 0.0;            ///< of recording scanned (free-living), 0 for a desk session
};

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
  /// The temperature term, when the fit has one (key "temperature", null otherwise).
  std::optional<TemperatureTerm> temperature;
  /// Where the observations came from (key "sources"; empty in files of older icocal).
  std::vector<CalibrationSource> sources;
  /// True when written although its verdict failed (`icocal autocal --force`): key "failed",
  /// with the reasons in "failed_reasons". Apply refuses such a file unless forced.
  bool failed = false;
  std::vector<std::string> failed_reasons;
  /// The local gravity the calibration was made under: calibrated output is in units of it
  /// (|A| = 1 local g); multiply by gravity.g_m_s2 for m/s².
  GravitySetting gravity;
  /// False for a file without the "gravity" key (written before the key existed, or by another
  /// tool): gravity then is the default (standard g, not set) and was never recorded.
  bool gravity_recorded = true;
  /// The gyroscope's calibration (key "gyro"), when the sensor has one and it was calibrated.
  std::optional<GyroBlock> gyro;

  /// The calibration A = S (V + O).
  const Calibration& calibration() const { return fit.calibration; }
  /// Calibrated acceleration (g) of a reading v (g) at temperature t (°C): S (v + O + K (t − T0)),
  /// the temperature term left out when the file has none or t is NaN.
  Vec3 calibratedFromG(const Vec3& v, double t) const {
    if (!temperature || std::isnan(t)) return fit.calibration.apply(v);
    return fit.calibration.S * (v + fit.calibration.O +
                                temperature->coefficients_g_per_c * (t - temperature->reference_c));
  }
  /// Calibrated acceleration (g) of a raw sample in the sensor's units:
  /// S ((raw − zero)/k + O + K (T − T0)).
  Vec3 calibratedG(const Sample& raw) const {
    return calibratedFromG(sensor.input.toG(raw), raw.temperature);
  }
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

/// The gravity a file used, in one line for people (`icocal info`, the report): "9.81920 m/s²
/// (WGS-84 …); output in local g", or that it was not set (standard g assumed), or, for a file
/// of older icocal, "not recorded: standard g assumed". Locale-free numbers.
std::string gravityText(const CalibrationFile& file);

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
