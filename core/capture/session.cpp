// Calibration session (see session.hpp and docs/capture.md).
#include "core/capture/session.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>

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

std::string format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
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

}  // namespace

std::string_view toString(CaptureMode m) {
  return m == CaptureMode::kAuto ? "auto" : "manual";
}

Session::Session(const SensorIdentity& device, const SessionOptions& options)
    : device_(device), options_(options), detector_(options.stillness, device.input) {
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
  // Poses captured before the journal started are written too, so the file is complete.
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
    }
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
  if (!journal_) return Ok{};
  JournalEntry e;
  e.op = op;
  if (observation) e.observation = *observation;
  e.target = target;
  auto st = journal_->write(e);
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
  if (detector_.status().state != StillState::kStill || detector_.runCaptured()) return false;
  // Checked when the hold is reached, and again while still if the poses changed (a retake
  // or undo during the hold, a new fit that moves the calibrated direction).
  if (event != StillEvent::kHoldReached && checked_revision_ == snapshot_.revision) return false;
  checked_revision_ = snapshot_.revision;
  const Vec3 v = detector_.status().window_mean_g;
  const bool calibrated = snapshot_.fit.has_value();
  const Vec3 direction = calibrated ? snapshot_.fit->calibration.apply(v) : v;
  const Nearest nearest = nearestTarget(direction);
  const double tolerance =
      calibrated ? options_.target_tolerance_deg : options_.uncalibrated_tolerance_deg;
  if (nearest.angle_deg > tolerance) return false;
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

Result<std::size_t> Session::captureNow() {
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
  Observation o = detector_.currentRun();
  const bool calibrated = snapshot_.fit.has_value();
  const Vec3 direction = calibrated ? snapshot_.fit->calibration.apply(o.mean) : o.mean;
  const Nearest nearest = nearestTarget(direction);
  const double tolerance =
      calibrated ? options_.target_tolerance_deg : options_.uncalibrated_tolerance_deg;
  if (nearest.angle_deg <= tolerance) {
    if (snapshot_.target_captured[static_cast<std::size_t>(nearest.target)]) {
      return Error{targetName(nearest.target) + " is already captured: retake it to replace it."};
    }
    o.target = nearest.target;
  }
  markRunCaptured();
  return capture(o);
}

void Session::markRunCaptured() {
  detector_.markCaptured();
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
  recompute();
  return st;
}

Status Session::clear() {
  observations_.clear();
  run_capture_.reset();
  if (detector_.runCaptured()) detector_.releaseCapture();
  const Status st = record(JournalOp::kClear, nullptr, kFreePose);
  recompute();
  return st;
}

void Session::setMode(CaptureMode mode) {
  options_.mode = mode;
  snapshot_.mode = mode;
}

// Leave-one-out residuals and outlier flags, in passes: each pass fits the unflagged poses
// without pose i and compares how far that fit misses pose i with how far it misses the
// poses it was fitted to. The worst pose beyond the limit is flagged and left out of the
// next pass, so one bad pose does not drag its neighbours' figures (with 12 poses and 9
// parameters a fit absorbs much of a single outlier).
void Session::leaveOneOut(std::vector<PoseReport>& poses) const {
  const std::size_t n = poses.size();
  std::vector<bool> flagged(n, false);
  std::vector<Observation> others;
  for (std::size_t pass = 0; pass < n; ++pass) {
    std::size_t unflagged = 0;
    for (std::size_t i = 0; i < n; ++i) unflagged += flagged[i] ? 0 : 1;
    // The fit without pose i needs at least 9 poses, and one more to be checked at all.
    if (unflagged <= static_cast<std::size_t>(kParameterCount)) break;
    double worst_ratio = 0.0;
    std::size_t worst = n;
    for (std::size_t i = 0; i < n; ++i) {
      others.clear();
      for (std::size_t j = 0; j < n; ++j) {
        if (j != i && !flagged[j]) others.push_back(poses[j].observation);
      }
      auto loo = estimateCalibration(others, options_.fit);
      if (!loo) {
        poses[i].loo_residual_mg = NAN;
        continue;
      }
      const double r_i = geometricResidual(loo->calibration, poses[i].observation.mean) * 1000.0;
      poses[i].loo_residual_mg = r_i;
      if (flagged[i]) continue;
      double others_sq = 0.0;
      for (const Observation& o : others) {
        const double r = geometricResidual(loo->calibration, o.mean) * 1000.0;
        others_sq += r * r;
      }
      const double others_rms = std::sqrt(others_sq / static_cast<double>(others.size()));
      const double limit =
          std::max(options_.outlier_floor_mg, options_.outlier_factor * others_rms);
      const double ratio = std::abs(r_i) / limit;
      if (ratio > worst_ratio) worst_ratio = ratio, worst = i;
    }
    if (worst_ratio <= 1.0 || worst == n) break;
    flagged[worst] = true;
  }
  for (std::size_t i = 0; i < n; ++i) poses[i].outlier = flagged[i];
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

  std::vector<Vec3> means;
  means.reserve(observations_.size());
  for (const Observation& o : observations_) {
    means.push_back(o.mean);
    if (o.target != kFreePose) s.target_captured[static_cast<std::size_t>(o.target)] = true;
  }
  const std::size_t n = observations_.size();
  s.coverage =
      static_cast<double>(std::count(s.target_captured.begin(), s.target_captured.end(), true)) /
      kTargetCount;
  s.rank = n == 0 ? 0 : designRank(means);

  if (s.rank == kParameterCount) {
    auto fit = fitCalibration(observations_, options_.fit);
    if (fit) {
      s.fit = std::move(*fit);
    } else {
      s.no_fit_reason = fit.error().message;
    }
  } else {
    s.no_fit_reason = n == 0 ? std::string(
                                   "No pose captured yet: hold the sensor still at the "
                                   "highlighted target.")
                             : describeRankDeficiency(means);
    // Which uncaptured targets bring the design to rank 9: greedily, farthest first.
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

  // Per pose: residual under the fit, leave-one-out residual (fit of the others), target angle.
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    PoseReport p;
    p.observation = observations_[i];
    const Vec3 a = s.fit ? s.fit->calibration.apply(p.observation.mean) : p.observation.mean;
    p.direction = a.normalized();
    if (p.observation.target != kFreePose) {
      p.target_angle_deg = angleDeg(
          p.direction, icosahedronTargets()[static_cast<std::size_t>(p.observation.target)]);
    }
    if (s.fit) {
      p.residual_mg = geometricResidual(s.fit->calibration, p.observation.mean) * 1000.0;
      sum_sq += p.residual_mg * p.residual_mg;
    }
    s.poses.push_back(p);
  }
  if (s.fit && n > 0) s.residual_rms_mg = std::sqrt(sum_sq / static_cast<double>(n));
  if (s.fit) leaveOneOut(s.poses);

  // Next pose.
  std::vector<Vec3> directions;
  for (const PoseReport& p : s.poses) directions.push_back(p.direction);
  const NextPose next = nextPose(directions, s.target_captured);
  s.next_target = next.target;
  s.next_direction = next.direction;

  // Verdict.
  Verdict& v = s.verdict;
  const VerdictThresholds& th = options_.verdict;
  if (!s.fit) {
    v.reasons.push_back(s.no_fit_reason);
    if (!s.targets_needed.empty()) {
      std::string need = "Still needed before a fit: ";
      for (std::size_t k = 0; k < s.targets_needed.size(); ++k) {
        need += (k ? ", " : "") + targetName(s.targets_needed[k]);
      }
      v.reasons.push_back(need + ".");
    }
  } else {
    FitJudgement judged = judgeFit(*s.fit, s.residual_rms_mg, th);
    std::vector<std::string>& fails = judged.fails;
    std::vector<std::string>& passes = judged.passes;
    if (judged.d_efficiency_failed) {
      // The D-efficiency failure is the first; say which pose to take and which to retake.
      std::string& msg = fails.front();
      msg.pop_back();  // its full stop
      if (s.next_target) msg += "; take " + targetName(*s.next_target) + " next";
      // Poses taken before the first fit were matched on the uncalibrated direction: now
      // that it is calibrated, name those that really lie far from their target.
      std::string far;
      for (std::size_t i = 0; i < s.poses.size(); ++i) {
        const PoseReport& p = s.poses[i];
        if (p.target_angle_deg > options_.target_tolerance_deg) {
          far += (far.empty() ? "" : ", ") + std::to_string(i + 1) + " (" +
                 format("%.0f°", p.target_angle_deg) + " from " + targetName(p.observation.target) +
                 ")";
        }
      }
      if (!far.empty()) msg += "; retake the poses far from their target: " + far;
      msg += ".";
    }
    int outliers = 0;
    for (std::size_t i = 0; i < s.poses.size(); ++i) {
      const PoseReport& p = s.poses[i];
      if (!p.outlier) continue;
      ++outliers;
      if (th.reject_outliers) {
        fails.push_back("Pose " + std::to_string(i + 1) +
                        (p.observation.target != kFreePose
                             ? " (" + targetName(p.observation.target) + ")"
                             : std::string(" (free)")) +
                        " is an outlier: the other poses predict it " +
                        format("%.1f mg", std::abs(p.loo_residual_mg)) + " off; retake it.");
      }
    }
    if (outliers == 0) {
      passes.push_back(n > static_cast<std::size_t>(kParameterCount)
                           ? std::string("No outlier pose.")
                           : std::string("Only 9 poses: nothing checks them against each other."));
    }
    v.good_enough = fails.empty();
    v.reasons = v.good_enough ? passes : fails;
  }
  refreshLive();
}

FitJudgement judgeFit(const FitResult& f, double residual_rms_mg, const VerdictThresholds& th) {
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
    j.fails.push_back("No residual to check the fit against: " + std::to_string(kParameterCount) +
                      " poses for " + std::to_string(kParameterCount) +
                      " parameters fit exactly; capture at least one more pose.");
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
                        "): take more poses or hold each longer.");
    }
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
  s.tolerance_deg =
      s.live_calibrated ? options_.target_tolerance_deg : options_.uncalibrated_tolerance_deg;
  if (!s.has_live_direction) {
    s.nearest_angle_deg = NAN;
    s.within_tolerance = false;
    return;
  }
  const bool window_valid =
      state != StillState::kSaturated && state != StillState::kGap && state != StillState::kNoData;
  const Vec3 v = window_valid ? s.stillness.window_mean_g : s.stillness.last_g;
  const Vec3 a = s.live_calibrated ? s.fit->calibration.apply(v) : v;
  if (!(a.norm() > 0.0) || !a.allFinite()) {
    s.has_live_direction = false;
    return;
  }
  s.live_direction = a.normalized();
  const Nearest nearest = nearestTarget(a);
  s.nearest_target = nearest.target;
  s.nearest_angle_deg = nearest.angle_deg;
  s.within_tolerance = nearest.angle_deg <= s.tolerance_deg;
  const bool captured = s.target_captured[static_cast<std::size_t>(nearest.target)];
  if (s.within_tolerance && captured && !detector_.runCaptured()) {
    s.capture_hint = targetName(nearest.target) + " is already captured: retake it to replace it.";
  } else if (!s.within_tolerance &&
             (state == StillState::kStill || state == StillState::kHolding)) {
    s.capture_hint = "Not at a target: the nearest is " + targetName(nearest.target) + ", " +
                     format("%.0f°", nearest.angle_deg) + " away (tolerance " +
                     format("%.0f°).", s.tolerance_deg);
  }
}

const SessionSnapshot& Session::snapshot() {
  refreshLive();
  return snapshot_;
}

}  // namespace icocal
