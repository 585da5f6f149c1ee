// A calibration session: turns a live sample stream into captured poses (auto at the 12
// icosahedron targets, or manual), owns the observations, refits after every change and
// hands the GUI a plain, copyable SessionSnapshot. Every change is journaled to disk as it
// happens (core/capture/journal.hpp), so a crash loses nothing captured. Thresholds:
// docs/capture.md.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/capture/sensor.hpp"
#include "core/capture/stillness.hpp"
#include "core/model/design.hpp"
#include "core/model/fit.hpp"
#include "core/model/observation.hpp"
#include "core/model/outliers.hpp"
#include "core/model/result.hpp"

namespace icocal {

class Journal;
enum class JournalOp;
struct JournalEntry;

/// How poses are taken.
enum class CaptureMode {
  kAuto,    ///< a still hold within the tolerance of an uncaptured target is captured
  kManual,  ///< only captureNow() captures (the current still run, anywhere)
};

/// "auto" or "manual".
std::string_view toString(CaptureMode m);

/// When a calibration is "good enough" (docs/capture.md explains each figure).
struct VerdictThresholds {
  double min_d_efficiency = 0.90;      ///< posterior D-efficiency of the captured design
  double max_residual_rms_mg = 10.0;   ///< RMS of |A| − 1 over the poses (GGIR: 10 mg)
  double max_scale_stderr = 0.002;     ///< standard error of each S entry (0.2 %)
  double max_offset_stderr_g = 0.002;  ///< standard error of each offset (2 mg)
  bool reject_outliers = true;         ///< an outlier pose makes the verdict "not yet"
  /// A session whose poses span more than this in temperature gets a warning: the model has
  /// no temperature term, and MEMS offsets drift by about 0.5–1 mg/°C (°C).
  double max_temperature_span_c = 2.0;
  OutlierOptions outliers;  ///< the outlier test (1 % false alarms per session)
};

/// The figures of a fit judged against the thresholds: each failed figure with what to do,
/// and each passed one. The Session adds its own pose hints; the report uses it as it is.
struct FitJudgement {
  std::vector<std::string> fails;
  std::vector<std::string> passes;
  bool d_efficiency_failed = false;
};

/// What a standard error over its limit asks for, when nothing is known of the poses.
inline constexpr std::string_view kMorePosesOrLonger = "take more poses or hold each longer";

/// Judges D-efficiency, the residual RMS over the poses (mg), every standard error, and
/// whether parameters were held ("cross-axis terms not calibrated: add tilted poses").
/// `more_poses` ends each standard-error line (judgePoses makes it precise from the poses).
FitJudgement judgeFit(const FitResult& fit, double residual_rms_mg,
                      const VerdictThresholds& thresholds,
                      std::string_view more_poses = kMorePosesOrLonger);

/// Everything a session is configured with (journaled with the device identity).
struct SessionOptions {
  StillnessOptions stillness;
  CaptureMode mode = CaptureMode::kAuto;
  /// Largest angle between the live direction and a target at which a pose is captured as
  /// that target, from the first pose to the last (°). 12 poses within 10° of their targets
  /// keep the design's D-efficiency above 93 % in 95 % of tours, within 15° above 86 %
  /// (docs/capture.md). Before the fit it applies to the uncalibrated direction.
  double target_tolerance_deg = 10.0;
  /// After a capture, an undo, a retake or a clear, and at the start, auto-capture waits until
  /// the sensor has turned by this much (°): a hold already captured, or a sensor lying where
  /// it was put down, is not taken (again) until the user turns it. More than a hand's tremor
  /// (~0.1°) and the noise of the direction, far less than the 63.4° between targets.
  double rearm_turn_deg = 5.0;
  /// Geometric (from the closed form) by default, with the documented per-pose model error
  /// of a MEMS part (kDefaultPoseModelErrorG) unless the device profile gives its own.
  FitOptions fit = [] {
    FitOptions f;
    f.pose_model_error_g = kDefaultPoseModelErrorG;
    return f;
  }();
  /// The outlier test (verdict.outliers) flags a pose whose externally studentised deleted
  /// residual exceeds the Bonferroni t quantile: docs/core.md, "Judging a fit".
  VerdictThresholds verdict;
};

/// One captured pose as the GUI lists it.
struct PoseReport {
  Observation observation;
  double residual_mg = NAN;  ///< |A| − 1 under the current fit (mg), NaN without a fit
  /// How far a fit of the other poses misses it (mg): the deleted residual r/(1 − h), NaN
  /// when the others do not predict it (too few poses).
  double loo_residual_mg = NAN;
  double t_statistic = NAN;        ///< its externally studentised deleted residual
  bool outlier = false;            ///< flagged by the outlier test (see VerdictThresholds)
  int twin = -1;                   ///< a pose it cannot be told from (its opposite), or −1
  double target_angle_deg = NAN;   ///< angle of its (calibrated) direction to its target
  Vec3 direction = Vec3::UnitZ();  ///< calibrated unit direction (uncalibrated before a fit)
};

/// The verdict on the current calibration, with its reasons in words.
struct Verdict {
  bool good_enough = false;
  /// When not good enough: what fails and what to do. When good: the figures that passed.
  /// Warnings (a temperature span) come last either way.
  std::vector<std::string> reasons;
  /// Indices of the poses the outlier test flagged, in pose order (0-based; shown 1-based).
  std::vector<std::size_t> outliers;
  /// Poses one of which is off while the test cannot tell which (OutlierReport::undecided),
  /// in pose order; none of them is among `outliers`.
  std::vector<std::size_t> undecided;
};

/// Largest minus smallest pose temperature (°C); NaN when fewer than two are known.
double temperatureSpan(std::span<const Observation> poses);

/// The verdict on a fit and the poses it was fitted to, the same for `icocal calibrate`,
/// `icocal fit` and the app: judgeFit's figures, the outlier test, the temperature span.
/// Poses are named by their target when they have one ("target 5"), else by number
/// ("pose 3"). `fit` is fitCalibration(poses, fit_options) (all poses finite).
struct PosesVerdict {
  Verdict verdict;
  OutlierReport outliers;
  double temperature_span_c = NAN;
  FitJudgement judged;  ///< before the outlier and temperature lines were added
};
/// With `recording_bouts` > 0 the first that many observations are a recording's still bouts
/// ("recording bout 3"), and the poses after them are numbered from 1.
PosesVerdict judgePoses(std::span<const Observation> poses, const FitResult& fit,
                        double residual_rms_mg, const FitOptions& fit_options,
                        const VerdictThresholds& thresholds, std::size_t recording_bouts = 0);

/// Where a session starts when the sensor already has a free-living calibration (the app's
/// "Start from a recording"): the recording's still bouts join every fit beside the desk poses,
/// and only the desk targets the recording does not cover are asked for.
struct RecordingBase {
  std::string label;                     ///< the recording's file name, as the person chose it
  double hours = 0.0;                    ///< of recording scanned
  std::vector<Observation> bouts;        ///< still bouts, temperature-corrected to reference_c
  std::vector<int> top_up_targets;       ///< desk targets still worth taking (0-based)
  double d_efficiency = NAN;             ///< posterior D-efficiency of the bouts alone
  bool has_temperature = false;          ///< the recording's fit has a temperature term…
  Vec3 k_g_per_c = Vec3::Zero();         ///< …K (g/°C)…
  double reference_c = 0.0;              ///< …its T0 (°C)…
  Vec3 k_stderr_g_per_c = Vec3::Zero();  ///< …and the standard errors of K
};

/// Moves observations to the base's reference temperature with its term, v + K (T − T0), or
/// (`to_reference` false) back to as read, v − K (T − T0). Those without a temperature, and
/// all of them when the base has no term, are left as they are.
void moveToReferenceTemperature(const RecordingBase& base, std::span<Observation> observations,
                                bool to_reference = true);
/// What a fit on a base uses: its bouts (already at T0), then the `desk` poses as read, moved
/// to T0 like the bouts.
std::vector<Observation> combinedObservations(const RecordingBase& base,
                                              std::span<const Observation> desk);
/// The thresholds for judging a fit on `base`: with its temperature term every pose is at T0,
/// so there is no temperature drift to warn of.
VerdictThresholds thresholdsWithBase(VerdictThresholds thresholds, const RecordingBase& base);

/// Counters of samples seen by the session.
struct SampleCounters {
  std::uint64_t received = 0;  ///< samples fed
  std::uint64_t accepted = 0;  ///< finite and in time order
  RejectedSamples rejected;    ///< by cause
};

/// A plain copy of the session's state: what the GUI reads each frame.
struct SessionSnapshot {
  std::uint64_t revision = 0;  ///< increments whenever the observations change
  CaptureMode mode = CaptureMode::kAuto;

  // Captured poses and their fit.
  std::vector<PoseReport> poses;
  std::array<bool, kTargetCount> target_captured{};
  std::optional<FitResult> fit;         ///< present from rank 9 on, when the fit succeeds
  std::string no_fit_reason;            ///< why there is no fit (rank, too few poses, solver)
  int rank = 0;                         ///< rank of the captured design (9 = all identifiable)
  double coverage = 0.0;                ///< targets captured / 12
  std::vector<int> targets_needed;      ///< before rank 9: uncaptured targets that reach it
  double residual_rms_mg = NAN;         ///< RMS of |A| − 1 over the poses under the fit (mg)
  std::optional<int> next_target;       ///< the target to take next (nullopt: all taken)
  Vec3 next_direction = Vec3::UnitZ();  ///< where to go next (a free direction when all taken)
  Verdict verdict;
  OutlierReport outlier_test;       ///< the test behind the poses' outlier flags
  double temperature_span_c = NAN;  ///< over the captured poses (°C)

  // The recording the session started from (none: recording_bouts == 0).
  std::string recording_label;
  std::size_t recording_bouts = 0;
  double recording_d_efficiency = NAN;
  std::vector<Vec3> recording_directions;  ///< bouts' unit directions (calibrated once fitted)
  std::array<bool, kTargetCount> target_from_recording{};  ///< covered by it: not asked for

  // Live.
  StillnessStatus stillness;     ///< state, progress 0–1, window mean and SD
  std::string not_still_reason;  ///< "moving", "saturated", "gap in data", … ("" when still)
  bool has_live_direction = false;
  Vec3 live_direction = Vec3::UnitZ();  ///< unit, calibrated once there is a fit
  bool live_calibrated = false;         ///< by the fit
  int nearest_target = 0;               ///< of the live direction
  double nearest_angle_deg = NAN;       ///< angle from the live direction to it (°)
  bool within_tolerance = false;        ///< nearest_angle_deg ≤ tolerance_deg
  double tolerance_deg = 0.0;           ///< SessionOptions::target_tolerance_deg
  /// Auto-capture is waiting for the sensor to turn (after a capture, an undo, at the start).
  bool awaiting_turn = false;
  std::string capture_hint;  ///< e.g. "target 4 already captured: retake to replace"
  SampleCounters samples;
  std::string journal_path;   ///< empty when not journaling
  std::string journal_error;  ///< last journal write failure ("" when fine)
};

/// A calibration session. Not thread-safe: feed and read it from one thread.
class Session {
 public:
  /// A session for a device (its nominal units convert the samples to g), not journaled.
  explicit Session(const SensorIdentity& device = {}, const SessionOptions& options = {});
  ~Session();
  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;

  /// Starts journaling to a new session file (refuses an existing one: reopen() it).
  Status startJournal(const std::string& path);
  /// Reopens a session file: device, settings and every captured pose restored exactly;
  /// further captures are appended to it. A file with damaged lines is recovered: its
  /// intact lines are replayed, the original is kept as PATH.damaged-N and the session file
  /// is rewritten with the intact lines only; recoveryNote() says what was lost.
  static Result<Session> reopen(const std::string& path);
  /// What reopen() recovered from a damaged file, for the user ("" when it was intact).
  const std::string& recoveryNote() const { return recovery_note_; }

  /// Feeds one raw sample. In auto mode, captures when a still hold is at a target.
  /// Returns true when this sample caused a capture.
  bool feed(const Sample& sample);
  /// Feeds many samples; returns how many captures they caused.
  int feed(std::span<const Sample> samples);

  /// Manual capture of the current still run at the nearest target, when within the tolerance
  /// and not yet captured. Refuses when not still, when no target is within the tolerance (the
  /// error names the nearest and how far it is; captureFree() takes a free pose), or when the
  /// nearest target is already captured (retake it first). Returns the index of the new pose.
  Result<std::size_t> captureNow();
  /// Captures the current still run as a free pose, wherever it is (refuses when not still or
  /// when the hold is captured already).
  Result<std::size_t> captureFree();
  /// Adds an observation from elsewhere (a file, a test), journaled like a capture.
  Result<std::size_t> addObservation(const Observation& observation);
  /// Removes the last captured pose.
  Status undo();
  /// Removes the pose of target k so it can be taken again.
  Status retake(int target);
  /// Removes all poses.
  Status clear();

  void setMode(CaptureMode mode);

  /// Starts from a recording's free-living calibration: its bouts join every fit and the
  /// targets it covers are no longer asked for. Replaces an earlier one. Journaled (the
  /// whole base, bouts and all), so a reopened session fits on it again.
  void startFromRecording(RecordingBase base);
  /// Forgets the recording: the desk poses alone again.
  void forgetRecording();
  const std::optional<RecordingBase>& recording() const { return recording_; }
  /// What the fit used: the recording's bouts, then the poses (fit.residuals_g's order).
  std::vector<Observation> fittedObservations() const;

  /// The state now (live fields refreshed on each call). Copy it for the GUI.
  const SessionSnapshot& snapshot();
  /// The captured observations, in capture order.
  std::span<const Observation> observations() const { return observations_; }
  const SensorIdentity& device() const { return device_; }
  const SessionOptions& options() const { return options_; }
  const StillnessDetector& detector() const { return detector_; }

 private:
  // recompute() does these in order: what the poses identify and the fit, which targets are
  // still needed, each pose's figures and outlier flag, and the verdict.
  void recompute();
  void fitPoses(std::span<const Vec3> means);
  void findTargetsNeeded(std::span<const Vec3> means);
  void reportPoses();
  void judge();
  void refreshLive();
  Status record(JournalOp op, const Observation* observation, int target);
  Status record(const JournalEntry& entry);
  Result<std::size_t> capture(Observation observation);
  std::optional<int> capturedIndexOf(int target) const;
  void markRunCaptured();
  void removed(std::size_t index);
  /// The still run at hand as an observation, or why it cannot be captured now.
  Result<Observation> stillRun() const;
  /// The direction of a reading v (g) as the session knows it: calibrated by the fit, else v.
  Vec3 aimed(const Vec3& v) const;
  /// Auto-capture waits for a turn from the direction at hand (a capture, an undo, a start).
  void awaitTurn();
  /// Re-arms auto-capture once the direction has turned by rearm_turn_deg from turn_from_.
  void watchTurn();

  SensorIdentity device_;
  SessionOptions options_;
  StillnessDetector detector_;
  std::vector<Observation> observations_;
  std::optional<RecordingBase> recording_;
  std::unique_ptr<Journal> journal_;
  SessionSnapshot snapshot_;
  std::string recovery_note_;
  std::uint64_t received_ = 0;
  std::uint64_t checked_revision_ = 0;      // poses revision at the last auto-capture check
  std::optional<std::size_t> run_capture_;  // index of the pose taken from the current run
  bool awaiting_turn_ = true;               // auto-capture waits for a turn (awaitTurn)
  std::optional<Vec3> turn_from_;           // the direction the turn is measured from
};

}  // namespace icocal
