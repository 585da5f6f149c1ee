// Exports of a calibration file for other tools: a C header for firmware and the observations
// as CSV (docs/calibration-file.md, "Exports").
#pragma once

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

/// What writeRecordingCsv writes.
struct RecordingCsvOptions {
  /// Calibrate with this file: raw → g with its nominal sensitivity and zero, then
  /// A = S (V + O). nullptr: the uncalibrated V in g, with `units`.
  const CalibrationFile* calibration = nullptr;
  InputUnits units;  ///< raw → g when there is no calibration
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
Result<ApplySummary> writeRecordingCsv(RecordingReader& input, const std::string& output_path,
                                       const RecordingCsvOptions& options);

/// Refuses a calibration in raw units (sensitivity ≠ 1) for an input whose reader gives g (the
/// wearables' files), saying what to do.
Status calibrationFitsInput(const CalibrationFile& calibration, const RecordingReader& input);

/// `icocal apply`: writeRecordingCsv with the calibration, t in the shortest form (the row
/// index / rate when the input has no time column), temperature when the input has it.
/// Refuses what calibrationFitsInput refuses.
Result<ApplySummary> applyCalibrationToRecording(const CalibrationFile& calibration,
                                                 RecordingReader& input,
                                                 const std::string& output_path,
                                                 const ApplyProgress& progress = {});

}  // namespace icocal
