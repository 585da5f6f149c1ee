// Free-living autocalibration of one recording, end to end (docs/autocal.md): stream the
// samples through the epoch finder, fit the temperature model to the still epochs, judge the
// result in the vocabulary GGIR's users know, and say which desk poses would complete the data.
// Callable from a worker thread (the GUI's "Start from a recording"): one call per recording,
// with a progress callback that may cancel.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/epoch_finder.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/recording.hpp"
#include "core/model/autocal_fit.hpp"
#include "core/model/gravity.hpp"  // kStandardGravity
#include "core/model/result.hpp"

namespace icocal {

struct AutocalRunOptions {
  EpochOptions epochs;
  AutocalOptions fit;
  /// Local gravity (m/s²) when given: the still norm is then gravity / 9.80665 g, the output
  /// in standard g. NaN (default): output in units of local g (|A| = 1 at rest), as GGIR.
  double gravity_m_s2 = NAN;
  /// Input units per g and zero for text recordings in counts (wearable readers give g).
  InputUnits units;
  /// Acceptance (GGIR: cal.error.end < 10 mg); the verdict fails above it.
  double max_error_after_mg = 10.0;
  /// The verdict also fails when a scale's standard error exceeds this (0.2 %, as the desk
  /// verdict) or an offset's exceeds max_offset_se_g.
  double max_scale_se = 0.002;
  double max_offset_se_g = 0.002;
  double sphere_crit_g = 0.3;  ///< GGIR's sphere criterion
  /// Called with the fraction of the file read (0..1, the fit's share last); false cancels.
  std::function<bool(double)> progress;
};

/// The options of `icocal autocal` as its flags give them (and icocal.autocal's keywords):
/// --temperature, --epoch, --max-sd, --model, --gravity, --scale, --zero, --range.
struct AutocalFlags {
  std::string temperature = "auto";
  double epoch_s = EpochOptions{}.epoch_s;
  double max_sd_mg = EpochOptions{}.max_sd_g * 1000.0;
  std::string model = "auto";
  double gravity = NAN;
  double scale = 1.0;
  std::vector<double> zero{0.0};
  double range_g = INFINITY;
};

/// Checks the flags and turns them into run options; an error names the flag and what it takes.
Result<AutocalRunOptions> autocalRunOptions(const AutocalFlags& flags);

/// The verdict, as in the desk verdict (issue 10): good enough or not, and why.
struct AutocalVerdict {
  bool good_enough = false;
  std::vector<std::string> reasons;  ///< what failed, or "recalibration done, no problems detected"
  std::string qc_message;            ///< the one line GGIR would print (its vocabulary)
};

/// Everything `icocal autocal` reports about one recording.
struct AutocalReport {
  std::string input;
  std::string format = "csv";
  std::string device, serial;
  double start_unix_s = NAN;  ///< first sample's time (Unix s when the file says so)
  bool unix_time = false;
  double rate_hz = 0.0;
  EpochCounts counts;
  double epoch_s = 10.0;
  SphereCoverage coverage;
  bool sphere_covered = false;
  std::size_t malformed_rows = 0;
  std::optional<AutocalFit> fit;  ///< absent when the fit was impossible
  std::string fit_error;          ///< why, when absent
  DeskTopUp top_up;
  AutocalVerdict verdict;
  double gravity_m_s2 = NAN;
  double seconds = 0.0;
  std::vector<StillEpoch> epochs;  ///< the still epochs found (the fit's data)
};

/// Reads and autocalibrates one recording. Errors only for a file that cannot be read (the
/// message names it); everything else, including a failed fit, is a report with a verdict.
Result<AutocalReport> autocalibrateRecording(const std::string& path,
                                             const AutocalRunOptions& options);
/// The same on a recording already open (its path() is the report's input), e.g. one whose
/// samples come from memory (the Python module's arrays).
Result<AutocalReport> autocalibrateRecording(RecordingReader& reader,
                                             const AutocalRunOptions& options);

/// Fits, judges and tops up still epochs already found (the library's core; `fit` learns
/// temperature through it too).
void judgeAutocalibration(AutocalReport& report, const AutocalRunOptions& options);

/// The report as `icocal autocal --json` prints it (keys in docs/autocal.md).
nlohmann::ordered_json autocalReportToJson(const AutocalReport& report);

/// The calibration file of a report: the still epochs as observations, the temperature term,
/// the source. Refuses a report without a fit; marks the file failed when the verdict failed.
Result<CalibrationFile> autocalCalibrationFile(const AutocalReport& report);

/// Observations (covariance diag(sd²/n)) of still epochs, one per epoch.
std::vector<Observation> epochsToObservations(std::span<const StillEpoch> epochs, double epoch_s);

/// When consecutive still epochs are one observation of the calibration file.
struct BoutMerge {
  double max_angle_deg = 1.0;           ///< from the bout's first epoch (the norm of a mean of
                                        ///< directions 1° apart is 0.15 mg short of theirs)
  double max_temperature_step_c = 1.0;  ///< from the bout's first epoch
};

/// Observations of still bouts: consecutive epochs of one run (StillEpoch::run) whose means stay
/// within max_angle_deg and whose temperatures stay within max_temperature_step_c of the bout's
/// first are one observation: the mean of their means and temperatures (A is linear in V and T,
/// so the calibrated mean is the mean of the calibrated epochs), samples and time span summed;
/// covariance Σ C_i / n² plus, from 3 epochs, the scatter of the epoch means / n (which sees
/// correlated noise and drift; counting the white noise twice errs on the safe side). A simulated
/// 7-day recording's 46,556 epochs make 721 observations (390 kB instead of 18.8 MB;
/// docs/autocal.md): the file stays small and the report's sphere readable, and every epoch still
/// counts.
std::vector<Observation> stillBoutsToObservations(std::span<const StillEpoch> epochs,
                                                  double epoch_s, const BoutMerge& merge = {});

}  // namespace icocal
