// `icocal calibrate` end to end, without its printing: the still windows of a raw recording
// (free poses), optionally the still bouts of a free-living prior, the fit, the verdict, the
// calibration in use checked on the same poses, and the JSON of `calibrate --json`. The CLI and
// the Python module (icocal.calibrate) both run this, so their numbers and keys are one.
#pragma once

#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/session.hpp"
#include "core/capture/stillness.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/recording.hpp"
#include "core/files/recording_base.hpp"
#include "core/model/fit.hpp"
#include "core/model/gravity.hpp"

namespace icocal {

/// The verdict's options that `calibrate` and `fit` share: --model, --gravity, --latitude,
/// --altitude, --pose-error.
struct VerdictFlags {
  std::string model = "auto";
  double gravity_m_s2 = NAN;
  double latitude_deg = NAN;
  double altitude_m = 0.0;
  double pose_error_mg = NAN;  ///< NaN: not given (the sensor's profile, else 2 mg)
};

/// The per-pose model error a run used, and where it came from (for the text and JSON).
struct PoseErrorSetting {
  double g = kDefaultPoseModelErrorG;
  std::string source = "default for a MEMS part";
};

/// Checks the options and puts the model and the per-pose error into `fit`; the gravity
/// setting they give. The per-pose error is --pose-error, else `profile_pose_error_g` (a
/// recording's `# pose_error_mg:`, from its device profile) when finite, else 2 mg; `used`,
/// when given, says which. An error names the option and what to do.
Result<GravitySetting> applyVerdictOptions(const VerdictFlags& flags, FitOptions& fit,
                                           double profile_pose_error_g = NAN,
                                           PoseErrorSetting* used = nullptr);

/// Recordings keep their whole still segments, so a pose needs less hold than the live
/// capture's 2 s (which leaves room for the operator): 1 s of stillness after the 0.5 s window
/// and the onset trim finds 2.5 s holds (docs/calibration-file.md, "Recordings").
inline constexpr double kRecordingHoldS = 1.0;

/// The options of `icocal calibrate` as its flags give them (and icocal.calibrate's keywords).
struct CalibrateFlags {
  double scale = NAN;        ///< --scale; NaN: the file's own units (header), else 1
  std::vector<double> zero;  ///< --zero; empty: the file's own zero, else 0
  double range_g = NAN;      ///< --range; NaN: the file's own range, else none
  double rate_hz = NAN;      ///< --rate, for files without a time column
  std::string time_unit = "auto";
  double hold_s = kRecordingHoldS;
  double window_s = StillnessOptions{}.window_s;
  double max_sd_mg = StillnessOptions{}.max_sd_g * 1000.0;
  std::string method = "geometric";
  std::string in_use;  ///< --cal FILE|auto: the calibration in use, checked on the same poses
  std::string prior;   ///< --prior: a free-living result or recording whose bouts join the fit
  VerdictFlags verdict;
  bool keep_gyroscope = false;  ///< open the recording with its gyroscope (ReaderOptions)
};

/// What a caller adds to a run (the CLI's gyroscope block, app/gyro_output.hpp): each is
/// optional.
struct CalibrateHooks {
  /// More option checks, after the prior is read and before the recording is opened: an error
  /// message (a refusal for the options), or empty.
  std::function<std::string()> check_options;
  /// Finds the still windows in place of findStillWindows (e.g. with the gyroscope's turns).
  std::function<StillWindows(RecordingReader&, const StillnessOptions&, const InputUnits&)>
      find_windows;
};

/// The calibration "still good" when its RMS on the poses is within this of the new fit's
/// (which is fitted to these very poses, so it is the lower one as a rule).
inline constexpr double kStillGoodMarginMg = 1.0;

/// --cal: the calibration the device uses now, on the same still poses as the new fit. RMS and
/// largest of |A(v)| − 1 g over the windows.
struct InUseCheck {
  std::string name;  ///< the file, or "the _icocal key in its header"
  CalibrationFile file;
  double rms_mg = NAN, max_mg = NAN;
  std::size_t poses = 0;
};

/// What a calibrate run read, fitted and judged.
struct CalibrateRun {
  std::string input;        ///< the recording's path as given
  std::string description;  ///< how it was understood (RecordingReader::describe)
  std::string serial;       ///< its device serial, when it says
  std::size_t samples_read = 0;
  std::vector<MalformedRow> malformed_rows;  ///< the first few
  std::size_t malformed = 0;
  InputUnits units;
  std::string units_note;  ///< " (units from the file)" or ""
  StillWindows found;
  std::optional<RecordingOutcome> prior;
  std::optional<FitResult> fit;  ///< absent when the poses cannot be fitted (`error` says why)
  std::string error;
  std::string hint;  ///< when the windows do not read about 1 g: check --scale and --zero
  PosesVerdict verdict;
  GravitySetting gravity;
  PoseErrorSetting pose_error;
  FitOptions fit_options;  ///< the fit's options, as the flags set them
  std::optional<InUseCheck> in_use;
};

/// Why a calibrate run was refused: its options (the CLI's exit status 2) or a file (1).
enum class CalibrateRefusal { kFile = 1, kOptions = 2 };

/// Opens the recording at `path` (as `icocal calibrate --input`) and runs. A failed fit is a
/// run (fit absent, `error` set), not an error; errors are refusals, `why` says which kind.
Result<CalibrateRun> calibrateRecording(const std::string& path, const CalibrateFlags& flags,
                                        CalibrateRefusal* why = nullptr,
                                        const CalibrateHooks& hooks = {});
/// The same on a recording already open (e.g. arrays in memory); read_options in `flags`
/// (--rate, --time-unit) are then the opener's business.
Result<CalibrateRun> calibrateRecording(RecordingReader& reader, const CalibrateFlags& flags,
                                        CalibrateRefusal* why = nullptr);

/// `icocal calibrate --json`.
nlohmann::json calibrateRunToJson(const CalibrateRun& run, const CalibrateFlags& flags);

/// The calibration file of a run with a fit (`--out`), its gravity recorded.
Result<CalibrationFile> calibrateRunCalibrationFile(const CalibrateRun& run);

}  // namespace icocal
