// Exports of a calibration file for other tools: a C header for firmware and the observations
// as CSV (docs/calibration-file.md, "Exports").
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/files/calibration_file.hpp"
#include "core/files/recording.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// A C99/C++ header defining the calibration as constants, with its provenance (device, date,
/// D-efficiency, errors) in a comment:
///   PREFIX_SENSITIVITY_PER_G, PREFIX_ZERO[3], PREFIX_S[3][3], PREFIX_O[3] (float, g) and
///   `static inline void prefix_apply(const float raw[3], float a_g[3])` computing
///   a = S ((raw − zero) / sensitivity + O)   (model.hpp, Ye & Su eq. 8).
/// With a temperature term, also PREFIX_K[3] (g/°C) and PREFIX_T0_C, and the function takes the
/// temperature, `prefix_apply(const float raw[3], float temperature_c, float a_g[3])`, so firmware
/// written for a calibration without K does not compile against one with it.
/// Floats are written with 9 significant digits, so they are the nearest float to each double.
/// `prefix` must be a C identifier of capitals, digits and '_' (assert).
std::string calibrationCHeader(const CalibrationFile& file, std::string_view prefix = "ICOCAL");

/// True when prefix is usable by calibrationCHeader ([A-Z_][A-Z0-9_]*, at most 32 chars).
bool isValidCPrefix(std::string_view prefix);

/// The observations as CSV, one row per pose, readable back by RecordingReader and `icocal fit`:
/// `#` comment lines with provenance, then the header
/// target,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,samples,t_start,t_end,temperature,
/// residual_mg — x,y,z the mean uncalibrated acceleration V (g), cov_* its covariance (g²),
/// t in s, temperature in °C (empty when unknown), residual |S(V+O)| − 1 in mg; numbers in the
/// shortest form that reads back to the same double.
std::string observationsCsv(const CalibrationFile& file);

/// What applying a calibration to a recording did.
struct ApplySummary {
  std::size_t samples = 0;                   ///< rows written
  std::size_t malformed = 0;                 ///< input rows skipped (RecordingReader)
  std::vector<MalformedRow> malformed_rows;  ///< the first few, with line numbers
  std::size_t saturated = 0;                 ///< samples with an axis at or beyond the range
  std::size_t first_saturated_line = 0;      ///< line of the first of them, 0 when none
  bool last_line_unterminated = false;       ///< the input's last line had no line end
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  /// With a calibration that has a temperature term K (T − T0): samples calibrated at their own
  /// temperature, and at CalibrationUse::temperature_c (they had none). Both 0 without K.
  std::size_t temperature_own = 0;
  std::size_t temperature_given = 0;
  /// CPU seconds of the thread that read and parsed the input, and of the one that converted
  /// and wrote (the same thread without read_ahead: then read_cpu_s is 0). With two free
  /// cores, the wall time is about the larger of the two.
  double read_cpu_s = 0.0;
  double write_cpu_s = 0.0;
};

/// Called now and then while applying (about every 1 MiB of output), for a progress bar: bytes of
/// the input read so far, its size (0 when unknown), bytes written so far.
using ApplyProgress =
    std::function<void(std::uint64_t bytes_in, std::uint64_t total_in, std::uint64_t bytes_out)>;

/// How a calibration file is used on a recording (`apply`, `convert --cal`).
struct CalibrationUse {
  /// °C at which to evaluate the temperature term K (T − T0) for samples with no temperature of
  /// their own (a recording without temperature, an empty cell). NaN: such a sample is refused,
  /// because leaving the term out would be a silent wrong number.
  double temperature_c = NAN;
  /// Use a file marked failed (`autocal --force`) anyway; otherwise it is refused.
  bool allow_failed = false;
};

/// What writeRecordingCsv writes.
struct RecordingCsvOptions {
  /// Calibrate with this file: raw → g with its nominal sensitivity and zero, then
  /// A = S (V + O + K (T − T0)) (K only when the file has a temperature term).
  /// nullptr: the uncalibrated V in g, with `units`.
  const CalibrationFile* calibration = nullptr;
  CalibrationUse use;  ///< with a calibration
  InputUnits units;    ///< raw → g when there is no calibration
  /// Always write the `temperature` column (empty when unknown); otherwise only when the input
  /// has one.
  bool always_temperature = false;
  /// t with exactly 6 decimals (µs); otherwise in the shortest form that reads back exactly.
  bool time_microseconds = false;
  /// Read and parse the input in a second thread while this one converts and writes.
  bool read_ahead = true;
  ApplyProgress progress;
};

/// Converts every sample of a recording of any format to CSV `t,x,y,z[,temperature]` in g,
/// streaming in constant memory: x, y, z with 9 decimals (1 ng steps, far below any
/// accelerometer's noise), temperature in the shortest form. Malformed rows and damaged blocks
/// are skipped and counted. The output goes to a temporary file renamed to output_path at the
/// end (after fdatasync), so a failed run leaves no partial file ("-" writes to standard output
/// directly). With read_ahead, parsing (one thread) overlaps conversion and writing (the other).
/// With a temperature term, a sample without temperature and no use.temperature_c stops the
/// run with an error naming its line (nothing is written).
Result<ApplySummary> writeRecordingCsv(RecordingReader& input, const std::string& output_path,
                                       const RecordingCsvOptions& options);

/// Refuses, saying what to do: a calibration in raw units (sensitivity ≠ 1) for an input whose
/// reader gives g (the wearables' files); a file marked failed (unless use.allow_failed); a
/// temperature term for an input without temperature (unless use.temperature_c is given).
Status calibrationFitsInput(const CalibrationFile& calibration, const RecordingReader& input,
                            const CalibrationUse& use = {});

/// `icocal apply`: writeRecordingCsv with the calibration, t in the shortest form (the row
/// index / rate when the input has no time column), temperature when the input has it.
/// Refuses what calibrationFitsInput refuses.
Result<ApplySummary> applyCalibrationToRecording(const CalibrationFile& calibration,
                                                 RecordingReader& input,
                                                 const std::string& output_path,
                                                 const ApplyProgress& progress = {},
                                                 const CalibrationUse& use = {});

/// `--cal auto`: the calibration a recording carries in its own header — the `_icocal` key of
/// an Axivity .cwa whose device was given one with `icocal send` (core/files/axivity_key.hpp):
/// S and O in g, model symmetric-9, dated by the key, no temperature term and no observations
/// (an in-memory record for apply/convert, not a file to write). Refused, saying why, when the
/// recording has no key or a damaged one.
Result<CalibrationFile> calibrationFromRecording(const RecordingReader& input);

/// The `_icocal` key's value for a calibration file, as `icocal send` writes it: refused for a
/// file marked failed or with a temperature term (the key carries S and O only), or without a
/// date.
Result<std::string> icocalKeyValueFor(const CalibrationFile& calibration, std::string_view name);

/// One sentence on what was done with the temperature term, for `apply`/`convert` to print:
/// "" when the calibration has none.
std::string describeTemperatureTerm(const CalibrationFile& calibration, const ApplySummary& s,
                                    const CalibrationUse& use);

}  // namespace icocal
