// Calibration session (see session.hpp and docs/capture.md).
#include "core/capture/session.hpp"

#include "core/model/number_text.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string_view>

#include "core/capture/journal.hpp"

namespace icocal {

namespace {

double angleDeg(const Vec3& a, const Vec3& b) {
  const double c = a.normalized().dot(b.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

// Targets are numbered 1–12 for people (as in `icocal design` and the paper's Table 2).
std::string targetName(int k) {
  return "target " + std::to_string(k + 1);
}

// A number in words for people, as snprintf(fmt, a) gives it in the "C" locale whatever the
// process's locale (std::to_chars; printf writes "2,5" under de_DE once setlocale was
// called): fmt is text with one "%.Nf" (N one digit) and "%%" for a percent sign.
JournalEntry baseEntry(const RecordingBase& base) {
  JournalEntry e;
  e.op = JournalOp::kBase;
  e.base = base;
  return e;
}

std::string format(const char* fmt, double a) {
  std::string out;
  for (const char* p = fmt; *p; ++p) {
    if (*p != '%') {
      out += *p;
    } else if (p[1] == '%') {
      out += '%';
      ++p;
    } else {
      assert(p[1] == '.' && p[2] >= '0' && p[2] <= '9' && p[3] == 'f');
      appendFixed(out, a, p[2] - '0');
      p += 3;
    }
  }
  return out;
}

struct Nearest {
  int target = 0;
  double angle_deg = 180.0;
};

Nearest nearestTarget(const Vec3& direction) {
  Nearest best;
  double best_dot = -2.0;
  const auto& targets = icosahedronTargets();
  const Vec3 u = direction.normalized();
  for (int k = 0; k < kTargetCount; ++k) {
    const double d = u.dot(targets[static_cast<std::size_t>(k)]);
    if (d > best_dot) best_dot = d, best.target = k;
  }
  best.angle_deg = std::acos(std::clamp(best_dot, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  return best;
}

// What the Capture panel says under the gauge about the pose at hand ("" when nothing).
std::string captureHint(const SessionSnapshot& s, const Nearest& nearest, StillState state,
                        bool run_captured) {
  const bool still = state == StillState::kStill || state == StillState::kHolding;
  const bool captured = s.target_captured[static_cast<std::size_t>(nearest.target)];
  if (s.within_tolerance && captured && !run_captured)
    return targetName(nearest.target) + " is already captured: retake it to replace it.";
  if (s.within_tolerance && s.awaiting_turn && !run_captured && still)
    return "Waiting for a turn: this hold is not captured automatically (it was just captured "
           "or undone, or the sensor has not moved since the start). Turn the sensor, or press "
           "Space to capture it here.";
  if (!s.within_tolerance && still)
    return "Not at a target: the nearest is " + targetName(nearest.target) + ", " +
           format("%.1f°", nearest.angle_deg) + " away; a pose is captured within " +
           format("%.0f°", s.tolerance_deg) + " (F captures a free pose here).";
  return std::string();
}

}  // namespace

std::string_view toString(CaptureMode m) {
  return m == CaptureMode::kAuto ? "auto" : "manual";
}

Session::Session(const SensorIdentity& device, const SessionOptions& options)
    : device_(device), options_(options), detector_(options.stillness, device.input) {
  // The device profile's per-pose model error, when it gives one, is the sensor's own figure.
  if (std::isfinite(device.pose_error_g)) options_.fit.pose_model_error_g = device.pose_error_g;
  snapshot_.mode = options_.mode;
  recompute();
}

Session::~Session() = default;
Session::Session(Session&&) noexcept = default;
Session& Session::operator=(Session&&) noexcept = default;

Status Session::startJournal(const std::string& path) {
  auto journal = Journal::create(path, device_, options_);
  if (!journal) return journal.error();
  journal_ = std::move(*journal);
  // A base and poses from before the journal started are written too: the file is complete.
  if (recording_) {
    auto st = journal_->write(baseEntry(*recording_));
    if (!st) return st;
  }
  for (const Observation& o : observations_) {
    JournalEntry e;
    e.observation = o;
    auto st = journal_->write(e);
    if (!st) return st;
  }
  snapshot_.journal_path = path;
  snapshot_.journal_error.clear();
  return Ok{};
}

Result<Session> Session::reopen(const std::string& path) {
  auto contents = Journal::read(path);
  if (!contents) return contents.error();
  Session session(contents->device, contents->options);
  for (const JournalEntry& e : contents->entries) {
    switch (e.op) {
      case JournalEntry::Op::kCapture:
        session.observations_.push_back(e.observation);
        break;
      case JournalEntry::Op::kUndo:
        if (!session.observations_.empty()) session.observations_.pop_back();
        break;
      case JournalEntry::Op::kRetake:
        if (auto i = session.capturedIndexOf(e.target)) {
          session.observations_.erase(session.observations_.begin() +
                                      static_cast<std::ptrdiff_t>(*i));
        }
        break;
      case JournalEntry::Op::kClear:
        session.observations_.clear();
        break;
      case JournalEntry::Op::kBase:
        session.recording_ = e.base;
        break;
      case JournalEntry::Op::kForgetBase:
        session.recording_.reset();
        break;
    }
  }
  if (contents->damaged_lines > 0) {
    auto kept = Journal::setAsideDamaged(path);
    if (!kept) return kept.error();
    session.recovery_note_ = "The session file " + path +
                             " was damaged: " + contents->damageSummary() +
                             ". The damaged original is kept as " + *kept + ".";
  }
  auto journal = Journal::append(path);
  if (!journal) return journal.error();
  session.journal_ = std::move(*journal);
  session.snapshot_.journal_path = path;
  session.recompute();
  return session;
}

std::optional<int> Session::capturedIndexOf(int target) const {
  for (std::size_t i = 0; i < observations_.size(); ++i) {
    if (observations_[i].target == target) return static_cast<int>(i);
  }
  return std::nullopt;
}

Status Session::record(JournalOp op, const Observation* observation, int target) {
  JournalEntry e;
  e.op = op;
  if (observation) e.observation = *observation;
  e.target = target;
  return record(e);
}

Status Session::record(const JournalEntry& entry) {
  if (!journal_) return Ok{};
  auto st = journal_->write(entry);
  snapshot_.journal_error = st ? std::string() : st.error().message;
  return st;
}

Result<std::size_t> Session::capture(Observation observation) {
  observations_.push_back(observation);
  const std::size_t index = observations_.size() - 1;
  const Status st = record(JournalOp::kCapture, &observations_.back(), observation.target);
  recompute();
  if (!st) return st.error();  // kept in memory; the journal error is in the snapshot too
  return index;
}

Result<std::size_t> Session::addObservation(const Observation& observation) {
  if (!observation.mean.allFinite() || !observation.covariance.allFinite()) {
    return Error{"The observation has a NaN or infinite mean or covariance; it was not added."};
  }
  if (observation.target != kFreePose) {
    if (observation.target < 0 || observation.target >= kTargetCount) {
      return Error{"Target index " + std::to_string(observation.target) + " is not 0..11."};
    }
    if (capturedIndexOf(observation.target)) {
      return Error{targetName(observation.target) + " is already captured: retake it first."};
    }
  }
  return capture(observation);
}

bool Session::feed(const Sample& sample) {
  ++received_;
  const StillEvent event = detector_.push(sample);
  if (options_.mode != CaptureMode::kAuto) return false;
  watchTurn();
  if (awaiting_turn_) return false;
  if (detector_.status().state != StillState::kStill || detector_.runCaptured()) return false;
  // Checked when the hold is reached, and again while still if the poses changed (a retake
  // or undo during the hold, a new fit that moves the calibrated direction).
  if (event != StillEvent::kHoldReached && checked_revision_ == snapshot_.revision) return false;
  checked_revision_ = snapshot_.revision;
  const Nearest nearest = nearestTarget(aimed(detector_.status().window_mean_g));
  if (nearest.angle_deg > options_.target_tolerance_deg) return false;
  if (snapshot_.target_captured[static_cast<std::size_t>(nearest.target)]) return false;
  Observation o = detector_.currentRun();
  o.target = nearest.target;
  markRunCaptured();
  (void)capture(o);  // a journal failure is shown in the snapshot; the pose is kept
  return true;
}

int Session::feed(std::span<const Sample> samples) {
  int captures = 0;
  for (const Sample& s : samples) captures += feed(s) ? 1 : 0;
  return captures;
}

Result<Observation> Session::stillRun() const {
  const StillnessStatus& st = detector_.status();
  if (st.state != StillState::kStill) {
    if (st.state == StillState::kHolding) {
      return Error{"Not still for long enough yet: hold the sensor still for " +
                   format("%.1f s.", options_.stillness.hold_s)};
    }
    return Error{"Not still (" + std::string(toString(st.state)) + "): hold the sensor still for " +
                 format("%.1f s, then capture.", options_.stillness.hold_s)};
  }
  if (detector_.runCaptured()) {
    return Error{"This hold is already captured: move to the next pose."};
  }
  return detector_.currentRun();
}

Result<std::size_t> Session::captureNow() {
  auto run = stillRun();
  if (!run) return run.error();
  Observation o = *run;
  const Nearest nearest = nearestTarget(aimed(o.mean));
  if (nearest.angle_deg > options_.target_tolerance_deg) {
    return Error{"Not at a target: the nearest is " + targetName(nearest.target) + ", " +
                 format("%.1f° away", nearest.angle_deg) + " (a pose is captured within " +
                 format("%.0f°", options_.target_tolerance_deg) +
                 " of its target). Turn closer, or press F to capture a free pose here."};
  }
  if (snapshot_.target_captured[static_cast<std::size_t>(nearest.target)]) {
    return Error{targetName(nearest.target) + " is already captured: retake it to replace it."};
  }
  o.target = nearest.target;
  markRunCaptured();
  return capture(o);
}

Result<std::size_t> Session::captureFree() {
  auto run = stillRun();
  if (!run) return run.error();
  Observation o = *run;
  o.target = kFreePose;
  markRunCaptured();
  return capture(o);
}

Vec3 Session::aimed(const Vec3& v) const {
  return snapshot_.fit ? snapshot_.fit->calibration.apply(v) : v;
}

void Session::awaitTurn() {
  awaiting_turn_ = true;
  turn_from_.reset();
  const StillnessStatus& st = detector_.status();
  if (st.has_reading && st.window_mean_g.norm() > 0.0) turn_from_ = st.window_mean_g.normalized();
}

void Session::watchTurn() {
  if (!awaiting_turn_) return;
  const StillnessStatus& st = detector_.status();
  // The window's mean, not the last sample: a spike of noise is not a turn.
  const Vec3& mean = st.window_mean_g;
  if (!st.has_reading || !(mean.norm() > 0.0) || !mean.allFinite()) return;
  const Vec3 now = mean.normalized();
  if (!turn_from_) {
    turn_from_ = now;  // the first reading: where the sensor was put down
    return;
  }
  if (angleDeg(now, *turn_from_) >= options_.rearm_turn_deg) awaiting_turn_ = false;
}

void Session::markRunCaptured() {
  detector_.markCaptured();
  awaitTurn();
  run_capture_ = observations_.size();  // the index capture() is about to give the pose
}

// Pose `index` was removed: when it was the one taken from the hold still going on, that hold
// may be captured again (an undo right after a capture, then Space, must work).
void Session::removed(std::size_t index) {
  if (!run_capture_) return;
  if (*run_capture_ == index) {
    run_capture_.reset();
    if (detector_.runCaptured()) detector_.releaseCapture();
  } else if (*run_capture_ > index) {
    --*run_capture_;
  }
}

Status Session::undo() {
  if (observations_.empty()) return Error{"Nothing to undo: no pose is captured."};
  observations_.pop_back();
  removed(observations_.size());
  const Status st = record(JournalOp::kUndo, nullptr, kFreePose);
  awaitTurn();
  recompute();
  return st;
}

Status Session::retake(int target) {
  if (target < 0 || target >= kTargetCount) {
    return Error{"There is no target index " + std::to_string(target) + " (0..11)."};
  }
  const auto i = capturedIndexOf(target);
  if (!i) return Error{targetName(target) + " is not captured: there is nothing to retake."};
  observations_.erase(observations_.begin() + static_cast<std::ptrdiff_t>(*i));
  removed(static_cast<std::size_t>(*i));
  const Status st = record(JournalOp::kRetake, nullptr, target);
  awaitTurn();
  recompute();
  return st;
}

Status Session::clear() {
  observations_.clear();
  run_capture_.reset();
  if (detector_.runCaptured()) detector_.releaseCapture();
  const Status st = record(JournalOp::kClear, nullptr, kFreePose);
  awaitTurn();
  recompute();
  return st;
}

void Session::setMode(CaptureMode mode) {
  options_.mode = mode;
  snapshot_.mode = mode;
}

void Session::startFromRecording(RecordingBase base) {
  recording_ = std::move(base);
  static_cast<void>(record(baseEntry(*recording_)));  // → journal_error
  recompute();
}

void Session::forgetRecording() {
  if (!recording_) return;
  recording_.reset();
  static_cast<void>(record(JournalOp::kForgetBase, nullptr, kFreePose));  // → journal_error
  recompute();
}

std::vector<Observation> Session::fittedObservations() const {
  if (!recording_) return observations_;
  return combinedObservations(*recording_, observations_);
}

void Session::recompute() {
  SessionSnapshot& s = snapshot_;
  ++s.revision;
  s.mode = options_.mode;
  s.poses.clear();
  s.target_captured.fill(false);
  s.fit.reset();
  s.no_fit_reason.clear();
  s.targets_needed.clear();
  s.residual_rms_mg = NAN;
  s.verdict = Verdict{};
  s.outlier_test = OutlierReport{};
  s.temperature_span_c = temperatureSpan(observations_);

  s.recording_label.clear();
  s.recording_bouts = 0;
  s.recording_d_efficiency = NAN;
  s.recording_directions.clear();
  s.target_from_recording.fill(false);
  std::vector<Vec3> means;
  means.reserve(observations_.size());
  if (recording_) {
    s.recording_label = recording_->label;
    s.recording_bouts = recording_->bouts.size();
    s.recording_d_efficiency = recording_->d_efficiency;
    for (const Observation& o : recording_->bouts) means.push_back(o.mean);
    s.target_from_recording.fill(true);
    for (int k : recording_->top_up_targets)
      if (k >= 0 && k < kTargetCount) s.target_from_recording[static_cast<std::size_t>(k)] = false;
    s.target_captured = s.target_from_recording;
  }
  for (const Observation& o : observations_) {
    means.push_back(o.mean);
    if (o.target != kFreePose) s.target_captured[static_cast<std::size_t>(o.target)] = true;
  }
  s.coverage =
      static_cast<double>(std::count(s.target_captured.begin(), s.target_captured.end(), true)) /
      kTargetCount;
  s.rank = means.empty() ? 0 : designRank(means);
  fitPoses(means);
  if (s.rank < kParameterCount) findTargetsNeeded(means);
  reportPoses();

  // Next pose.
  std::vector<Vec3> directions;
  for (const PoseReport& p : s.poses) directions.push_back(p.direction);
  const NextPose next = nextPose(directions, s.target_captured);
  s.next_target = next.target;
  s.next_direction = next.direction;

  judge();
  refreshLive();
}

// The fit: all nine parameters from rank 9; from 9 poses on, a design that leaves cross-axis
// terms undetermined (poses near the axes) fits offsets and scales with those held at 0.
void Session::fitPoses(std::span<const Vec3> means) {
  SessionSnapshot& s = snapshot_;
  const std::size_t n = means.size();
  if (n == 0) {
    s.no_fit_reason = "No pose captured yet: hold the sensor still at the highlighted target.";
    return;
  }
  if (s.rank == kParameterCount || n >= static_cast<std::size_t>(kParameterCount)) {
    auto fit = fitCalibration(recording_ ? fittedObservations() : observations_, options_.fit);
    if (fit) {
      s.fit = std::move(*fit);
      return;
    }
    s.no_fit_reason = fit.error().message;
    return;
  }
  s.no_fit_reason = describeRankDeficiency(means);
}

// Which uncaptured targets bring the design to rank 9: greedily, farthest first.
void Session::findTargetsNeeded(std::span<const Vec3> means) {
  SessionSnapshot& s = snapshot_;
  std::vector<Vec3> design;
  for (const Vec3& m : means) design.push_back(m.normalized());
  std::array<bool, kTargetCount> taken = s.target_captured;
  int rank = s.rank;
  const auto& targets = icosahedronTargets();
  while (rank < kParameterCount) {
    int best = -1;
    double best_angle = -1.0;
    for (int k = 0; k < kTargetCount; ++k) {
      if (taken[static_cast<std::size_t>(k)]) continue;
      double nearest = 180.0;
      for (const Vec3& d : design)
        nearest = std::min(nearest, angleDeg(d, targets[static_cast<std::size_t>(k)]));
      if (nearest > best_angle) best_angle = nearest, best = k;
    }
    if (best < 0) break;
    taken[static_cast<std::size_t>(best)] = true;
    design.push_back(targets[static_cast<std::size_t>(best)]);
    const int new_rank = designRank(design);
    if (new_rank > rank) {
      s.targets_needed.push_back(best);
      rank = new_rank;
    } else {
      design.pop_back();
    }
  }
  std::sort(s.targets_needed.begin(), s.targets_needed.end());
}

// Per pose: residual under the fit, target angle, and (from judge) the outlier test's figures.
void Session::reportPoses() {
  SessionSnapshot& s = snapshot_;
  double sum_sq = 0.0;
  for (const Observation& o : observations_) {
    PoseReport p;
    p.observation = o;
    p.direction = aimed(o.mean).normalized();
    if (o.target != kFreePose) {
      p.target_angle_deg =
          angleDeg(p.direction, icosahedronTargets()[static_cast<std::size_t>(o.target)]);
    }
    if (s.fit) {
      p.residual_mg = geometricResidual(s.fit->calibration, o.mean) * 1000.0;
      sum_sq += p.residual_mg * p.residual_mg;
    }
    s.poses.push_back(p);
  }
  std::size_t fitted = s.poses.size();
  if (recording_) {
    for (const Observation& o : recording_->bouts) {
      s.recording_directions.push_back(aimed(o.mean).normalized());
      if (!s.fit) continue;
      const double r = geometricResidual(s.fit->calibration, o.mean) * 1000.0;
      sum_sq += r * r;
      ++fitted;
    }
  }
  if (s.fit && fitted > 0) s.residual_rms_mg = std::sqrt(sum_sq / static_cast<double>(fitted));
}

// The verdict: missing targets first, then the fit's figures, outliers and temperature.
void Session::judge() {
  SessionSnapshot& s = snapshot_;
  Verdict& v = s.verdict;
  std::string missing;
  int missing_count = 0;
  for (int k = 0; k < kTargetCount; ++k) {
    if (s.target_captured[static_cast<std::size_t>(k)]) continue;
    missing += (missing.empty() ? "" : ", ") + std::to_string(k + 1);
    ++missing_count;
  }
  std::string missing_line;
  if (missing_count > 0 && !s.poses.empty()) {
    missing_line = (missing_count == 1 ? "Target " : "Targets ") + missing +
                   (missing_count == 1 ? " is" : " are") + " not captured yet";
    if (s.next_target) missing_line += ": take " + targetName(*s.next_target) + " next";
    missing_line += ".";
  }
  if (!s.fit) {
    if (!missing_line.empty()) v.reasons.push_back(missing_line);
    v.reasons.push_back(s.no_fit_reason);
    if (!s.targets_needed.empty()) {
      std::string need = "Still needed before a fit: ";
      for (std::size_t k = 0; k < s.targets_needed.size(); ++k) {
        need += (k ? ", " : "") + targetName(s.targets_needed[k]);
      }
      v.reasons.push_back(need + ".");
    }
    return;
  }
  const std::size_t bouts = recording_ ? recording_->bouts.size() : 0;
  PosesVerdict pv = judgePoses(
      fittedObservations(), *s.fit, s.residual_rms_mg, options_.fit,
      recording_ ? thresholdsWithBase(options_.verdict, *recording_) : options_.verdict, bouts);
  s.outlier_test = pv.outliers;
  for (std::size_t i = 0; i < s.poses.size() && bouts + i < pv.outliers.poses.size(); ++i) {
    const PoseCheck& c = pv.outliers.poses[bouts + i];
    PoseReport& p = s.poses[i];
    p.loo_residual_mg = c.checkable ? c.deleted_residual_g * 1000.0 : NAN;
    p.t_statistic = c.checkable ? c.t : NAN;
    p.outlier = c.outlier;
    p.twin = c.twin;
  }
  v = pv.verdict;
  if (pv.judged.d_efficiency_failed) {
    // Say which pose to take and which to retake. Poses taken before the first fit were
    // matched on the uncalibrated direction: now that it is calibrated, name those that
    // really lie far from their target.
    std::string far;
    for (std::size_t i = 0; i < s.poses.size(); ++i) {
      const PoseReport& p = s.poses[i];
      if (p.target_angle_deg > options_.target_tolerance_deg) {
        // Named by target, the one numbering of the app (a pose index shifts when one is
        // removed).
        far += (far.empty() ? "" : ", ") + targetName(p.observation.target) + " (" +
               format("%.0f°", p.target_angle_deg) + " off)";
      }
    }
    for (std::string& msg : v.reasons) {
      if (msg.rfind("D-efficiency", 0) != 0) continue;
      msg.pop_back();  // its full stop
      if (s.next_target) msg += "; take " + targetName(*s.next_target) + " next";
      if (!far.empty()) msg += "; retake the poses far from their target: " + far;
      msg += ".";
    }
  }
  if (!missing_line.empty()) {
    if (v.good_enough) v.reasons.clear();  // the passes are not what to read first
    v.good_enough = false;
    v.reasons.insert(v.reasons.begin(), missing_line);
  }
}

namespace {

/// What a standard error over its limit asks for. When the per-pose model error outweighs a
/// typical hold's own noise, a longer hold cannot bring it down, only more poses can: say so
/// instead of "or hold each longer".
std::string morePosesAdvice(std::span<const Observation> poses, double model_error_g) {
  std::vector<double> noise;
  for (const Observation& o : poses)
    if (o.covariance.allFinite() && o.covariance.trace() > 0.0)
      noise.push_back(std::sqrt(o.covariance.trace() / 3.0));
  if (noise.empty() || !(model_error_g > 0.0)) return std::string(kMorePosesOrLonger);
  std::nth_element(noise.begin(), noise.begin() + static_cast<std::ptrdiff_t>(noise.size() / 2),
                   noise.end());
  const double hold = noise[noise.size() / 2];
  if (model_error_g < hold) return std::string(kMorePosesOrLonger);
  return "take more poses, e.g. between the targets (holding each " +
         format("longer does not help: the part's %.1f mg", model_error_g * 1e3) +
         format(" of per-pose error outweighs a hold's %.1f mg of noise)", hold * 1e3);
}

std::string poseName(std::span<const Observation> poses, std::size_t i, bool capital,
                     std::size_t bouts = 0) {
  if (i < bouts)
    return std::string(capital ? "Recording bout " : "recording bout ") + std::to_string(i + 1);
  const int t = poses[i].target;
  if (t != kFreePose) return std::string(capital ? "Target " : "target ") + std::to_string(t + 1);
  return std::string(capital ? "Pose " : "pose ") + std::to_string(i - bouts + 1);
}

}  // namespace

void moveToReferenceTemperature(const RecordingBase& base, std::span<Observation> observations,
                                bool to_reference) {
  if (!base.has_temperature) return;
  const double sign = to_reference ? 1.0 : -1.0;
  for (Observation& o : observations) {
    if (std::isfinite(o.temperature))
      o.mean += sign * base.k_g_per_c * (o.temperature - base.reference_c);
  }
}

std::vector<Observation> combinedObservations(const RecordingBase& base,
                                              std::span<const Observation> desk) {
  std::vector<Observation> all = base.bouts;
  const std::size_t first_desk = all.size();
  all.insert(all.end(), desk.begin(), desk.end());
  moveToReferenceTemperature(base, std::span(all).subspan(first_desk));
  return all;
}

VerdictThresholds thresholdsWithBase(VerdictThresholds thresholds, const RecordingBase& base) {
  if (base.has_temperature) thresholds.max_temperature_span_c = INFINITY;
  return thresholds;
}

double temperatureSpan(std::span<const Observation> poses) {
  double lo = INFINITY, hi = -INFINITY;
  int known = 0;
  for (const Observation& o : poses) {
    if (!std::isfinite(o.temperature)) continue;
    lo = std::min(lo, o.temperature), hi = std::max(hi, o.temperature), ++known;
  }
  return known >= 2 ? hi - lo : NAN;
}

PosesVerdict judgePoses(std::span<const Observation> poses, const FitResult& fit,
                        double residual_rms_mg, const FitOptions& fit_options,
                        const VerdictThresholds& th, std::size_t bouts) {
  PosesVerdict out;
  out.judged = judgeFit(fit, residual_rms_mg, th,
                        morePosesAdvice(poses.subspan(std::min(bouts, poses.size())),
                                        fit_options.pose_model_error_g));
  out.outliers = checkOutliers(poses, fit, fit_options, th.outliers);
  out.temperature_span_c = temperatureSpan(poses);
  std::vector<std::string> fails = out.judged.fails, passes = out.judged.passes;
  const OutlierReport& test = out.outliers;
  std::vector<bool> named(poses.size(), false);
  for (std::size_t i : test.outliers) {
    if (named[i]) continue;
    named[i] = true;
    const PoseCheck& c = test.poses[i];
    const std::string off = format("%.0f mg", std::abs(c.deleted_residual_g) * 1000.0);
    std::string line;
    if (c.twin >= 0) {
      // The 12 icosahedron poses cannot tell a pose from its opposite: name both.
      const auto j = static_cast<std::size_t>(c.twin);
      named[j] = true;
      const bool opposite = poses[i].mean.normalized().dot(poses[j].mean.normalized()) < -0.9;
      line = poseName(poses, i, true, bouts) +
             (opposite ? " or its opposite, " + poseName(poses, j, false, bouts) + ","
                       : " or " + poseName(poses, j, false, bouts) +
                             " (the test cannot tell these two apart)") +
             " is off by about " + off + ": retake " + poseName(poses, i, false, bouts) +
             "; if they still disagree, retake " + poseName(poses, j, false, bouts) + ".";
    } else {
      line = poseName(poses, i, true, bouts) +
             (i >= bouts && poses[i].target != kFreePose
                  ? " (pose " + std::to_string(i - bouts + 1) + ")"
                  : "") +
             " is an outlier: the other poses predict it " + off + " off (" +
             format("|t| = %.1f", std::abs(c.t)) + format(" > %.1f", test.critical_t) +
             "); retake it.";
    }
    if (th.reject_outliers)
      fails.push_back(line);
    else
      passes.push_back("Not rejected: " + line);
  }
  if (!test.undecided.empty()) {
    // Too few residual degrees of freedom to say which (10 poses for 9 parameters: every
    // pose's residual is the same one number). Name them all, flag none.
    double low = INFINITY, high = 0.0;
    std::string names;
    for (std::size_t k = 0; k < test.undecided.size(); ++k) {
      const std::size_t i = test.undecided[k];
      const double off = std::abs(test.poses[i].deleted_residual_g) * 1000.0;
      low = std::min(low, off);
      high = std::max(high, off);
      names += (k ? ", " : "") + poseName(poses, i, false, bouts);
    }
    fails.push_back("The poses disagree: one of " + names + " is off (by " + format("%.0f", low) +
                    format("–%.0f mg", high) + ", depending on which), and " +
                    std::to_string(poses.size()) +
                    " poses cannot tell which. Capture more poses; the test then names it.");
  }
  if (test.tested && test.outliers.empty() && test.undecided.empty()) {
    passes.push_back("No outlier pose (" + format("%.0f %%", th.outliers.family_alpha * 100) +
                     " false alarms per session).");
  } else if (!test.tested && fit.dof >= 1) {
    fails.push_back("Capture " + std::to_string(test.more_poses_needed) + " more pose" +
                    (test.more_poses_needed == 1 ? "" : "s") + " to check for outliers.");
  }
  out.verdict.good_enough = fails.empty();
  out.verdict.reasons = out.verdict.good_enough ? passes : fails;
  for (std::size_t i : test.outliers) out.verdict.outliers.push_back(i);
  std::sort(out.verdict.outliers.begin(), out.verdict.outliers.end());
  out.verdict.undecided = test.undecided;
  if (out.temperature_span_c > th.max_temperature_span_c) {
    out.verdict.reasons.push_back(
        "Warning: the temperature changed by " + format("%.1f °C", out.temperature_span_c) +
        " over the poses (more than " + format("%.1f °C", th.max_temperature_span_c) +
        "); the model has no temperature term, so calibrate at a steady temperature.");
  }
  return out;
}

FitJudgement judgeFit(const FitResult& f, double residual_rms_mg, const VerdictThresholds& th,
                      std::string_view more_poses) {
  FitJudgement j;
  const std::string d_eff = format("%.1f %%", f.design.d_efficiency * 100.0);
  if (f.design.d_efficiency < th.min_d_efficiency) {
    j.d_efficiency_failed = true;
    j.fails.push_back("D-efficiency " + d_eff + " is below " +
                      format("%.0f %%", th.min_d_efficiency * 100.0) +
                      ": the poses do not cover the sphere well enough.");
  } else {
    j.passes.push_back("D-efficiency " + d_eff + " ≥ " +
                       format("%.0f %%.", th.min_d_efficiency * 100.0));
  }
  const std::string rms = format("%.2f mg", residual_rms_mg);
  if (f.dof <= 0) {
    // As many poses as parameters: the fit passes through every pose, whatever their errors.
    const int free = static_cast<int>(std::count(f.held.begin(), f.held.end(), false));
    j.fails.push_back("No residual to check the fit against: " + std::to_string(f.observations) +
                      " poses for " + std::to_string(free) + " parameters fit exactly; capture " +
                      std::to_string(1 - f.dof) + " more pose" + (f.dof == 0 ? "" : "s") +
                      " to check for outliers.");
  } else if (!(residual_rms_mg <= th.max_residual_rms_mg)) {
    j.fails.push_back("Residual RMS " + rms + " is over " +
                      format("%.1f mg", th.max_residual_rms_mg) +
                      ": some poses were not still or not static; retake the outliers.");
  } else {
    j.passes.push_back("Residual RMS " + rms + " ≤ " + format("%.1f mg.", th.max_residual_rms_mg));
  }
  double worst_scale = 0.0, worst_offset = 0.0;
  for (int k = 0; k < kParameterCount; ++k) {
    const double se = f.standard_errors[k];
    const bool is_offset = k >= 6;
    const double limit = is_offset ? th.max_offset_stderr_g : th.max_scale_stderr;
    (is_offset ? worst_offset : worst_scale) = std::max(is_offset ? worst_offset : worst_scale, se);
    if (!(se <= limit)) {
      j.fails.push_back(std::string("Standard error of ") + kParameterNames[k] + " is " +
                        (is_offset ? format("%.2f mg", se * 1000.0) + " (limit " +
                                         format("%.1f mg", limit * 1000.0)
                                   : format("%.4f", se) + " (limit " + format("%.4f", limit)) +
                        "): " + std::string(more_poses) + ".");
    }
  }
  bool cross_held = false;
  for (int k : {1, 2, 4}) cross_held = cross_held || f.held[k];
  if (cross_held) {
    std::string names;
    for (const std::string& n : heldNames(f.held)) names += (names.empty() ? "" : ", ") + n;
    j.fails.push_back("Cross-axis terms not calibrated (" + names +
                      " held at 0): add tilted poses (the icosahedron targets).");
  }
  if (worst_scale <= th.max_scale_stderr && worst_offset <= th.max_offset_stderr_g) {
    j.passes.push_back("Largest standard errors " + format("%.4f", worst_scale) + " (S) and " +
                       format("%.2f mg", worst_offset * 1000.0) + " (O) within limits.");
  }
  return j;
}

void Session::refreshLive() {
  SessionSnapshot& s = snapshot_;
  s.stillness = detector_.status();
  const StillState state = s.stillness.state;
  s.not_still_reason = state == StillState::kStill || state == StillState::kHolding
                           ? std::string()
                           : std::string(toString(state));
  s.samples.received = received_;
  s.samples.accepted = detector_.accepted();
  s.samples.rejected = detector_.rejected();
  s.capture_hint.clear();
  s.has_live_direction = s.stillness.has_reading;
  s.live_calibrated = s.fit.has_value();
  s.tolerance_deg = options_.target_tolerance_deg;
  s.awaiting_turn = options_.mode == CaptureMode::kAuto && awaiting_turn_;
  if (!s.has_live_direction) {
    s.nearest_angle_deg = NAN;
    s.within_tolerance = false;
    return;
  }
  const bool window_valid =
      state != StillState::kSaturated && state != StillState::kGap && state != StillState::kNoData;
  const Vec3 a = aimed(window_valid ? s.stillness.window_mean_g : s.stillness.last_g);
  if (!(a.norm() > 0.0) || !a.allFinite()) {
    s.has_live_direction = false;
    return;
  }
  s.live_direction = a.normalized();
  const Nearest nearest = nearestTarget(a);
  s.nearest_target = nearest.target;
  s.nearest_angle_deg = nearest.angle_deg;
  s.within_tolerance = nearest.angle_deg <= s.tolerance_deg;
  s.capture_hint = captureHint(s, nearest, state, detector_.runCaptured());
}

const SessionSnapshot& Session::snapshot() {
  refreshLive();
  return snapshot_;
}

}  // namespace icocal
