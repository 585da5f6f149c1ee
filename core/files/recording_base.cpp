#include "core/files/recording_base.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/model/autocal_fit.hpp"
#include "core/model/design.hpp"
#include "core/model/number_text.hpp"

namespace icocal {

namespace {

std::string fileName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

/// The desk targets (0-based, each once) that bring the bouts' design to the goal, in the
/// order the top-up gives them; every target when the bouts alone do not identify the fit.
std::vector<int> topUpTargets(const DeskTopUp& top_up) {
  std::vector<int> targets;
  const std::size_t n =
      top_up.to_reach ? static_cast<std::size_t>(*top_up.to_reach) : top_up.targets.size();
  for (std::size_t i = 0; i < n && i < top_up.targets.size(); ++i) {
    const int k = top_up.targets[i] - 1;
    if (k >= 0 && k < kTargetCount && std::find(targets.begin(), targets.end(), k) == targets.end())
      targets.push_back(k);
  }
  return targets;
}

/// The rest of a base once its bouts and temperature term are in: the bouts corrected to
/// T0, the design's D-efficiency, the desk top-up and the summary.
void completeBase(RecordingOutcome& out) {
  RecordingBase& b = out.base;
  moveToReferenceTemperature(b, b.bouts);
  std::vector<Vec3> directions;
  for (const Observation& o : b.bouts) directions.push_back(o.mean);
  const DeskTopUp top_up = suggestDeskTopUp(directions);
  b.d_efficiency = top_up.d_free_living;
  b.top_up_targets = topUpTargets(top_up);
  out.summary = recordingBaseSummary(b);
}

}  // namespace

std::string recordingBaseSummary(const RecordingBase& base) {
  std::string s = base.label + ": " + std::to_string(base.bouts.size()) + " still bout" +
                  (base.bouts.size() == 1 ? "" : "s");
  if (base.hours > 0) s += " over " + fixedText(base.hours, 1) + " h";
  s += ", D-efficiency " + fixedText(base.d_efficiency * 100.0, 0) + " %";
  if (base.top_up_targets.empty()) {
    s += "; no desk pose needed";
  } else {
    s += "; desk top-up: target";
    s += base.top_up_targets.size() == 1 ? " " : "s ";
    for (std::size_t i = 0; i < base.top_up_targets.size(); ++i)
      s += (i ? ", " : "") + std::to_string(base.top_up_targets[i] + 1);
  }
  return s;
}

Result<RecordingOutcome> outcomeFromReport(const AutocalReport& report) {
  if (!report.fit)
    return Error{
        "cannot start from " + fileName(report.input) + ": " +
        (report.fit_error.empty() ? std::string("the free-living fit failed") : report.fit_error)};
  if (report.epochs.empty())
    return Error{"cannot start from " + fileName(report.input) + ": it has no still bouts"};
  RecordingOutcome out;
  RecordingBase& b = out.base;
  b.label = fileName(report.input);
  out.serial = report.serial;
  b.hours = static_cast<double>(report.counts.epochs) * report.epoch_s / 3600.0;
  // Bouts, not epochs: consecutive epochs of one still bout share its model error, so as
  // separate poses they would weigh as many independent ones (and give the same observations
  // as the autocal result file of this recording).
  b.bouts = stillBoutsToObservations(report.epochs, report.epoch_s);
  const TemperatureCalibration& c = report.fit->calibration;
  if (c.uses_temperature) {
    b.has_temperature = true;
    b.k_g_per_c = c.K;
    b.reference_c = c.reference_c;
    b.k_stderr_g_per_c = report.fit->standard_errors.tail<3>();
  }
  completeBase(out);
  if (!report.verdict.good_enough) out.warnings = report.verdict.reasons;
  return out;
}

Result<RecordingOutcome> outcomeFromCalibrationFile(const CalibrationFile& file,
                                                    const std::string& path) {
  const auto free_living =
      std::find_if(file.sources.begin(), file.sources.end(),
                   [](const CalibrationSource& s) { return s.kind == "free-living"; });
  if (free_living == file.sources.end())
    return Error{fileName(path) +
                 " is a desk calibration, not a free-living one: open the recording itself, or "
                 "Verify this file in the Verify panel"};
  if (std::any_of(file.sources.begin(), file.sources.end(),
                  [](const CalibrationSource& s) { return s.kind == "desk"; }))
    return Error{fileName(path) +
                 " already holds desk poses beside its free-living bouts: start from the "
                 "free-living result (icocal autocal --out) or the recording itself, so that "
                 "no pose counts twice"};
  if (file.observations.empty())
    return Error{"cannot start from " + fileName(path) + ": it holds no still bouts"};
  RecordingOutcome out;
  RecordingBase& b = out.base;
  b.label = fileName(path);
  out.serial = file.sensor.serial;
  b.hours = free_living->hours;
  b.bouts = file.observations;
  if (file.temperature) {
    b.has_temperature = true;
    b.k_g_per_c = file.temperature->coefficients_g_per_c;
    b.reference_c = file.temperature->reference_c;
    b.k_stderr_g_per_c = file.temperature->stderr_g_per_c;
  }
  completeBase(out);
  if (file.failed) out.warnings = file.failed_reasons;
  return out;
}

Result<RecordingOutcome> readRecordingBase(const std::string& path,
                                           const std::function<bool(double)>& progress) {
  if (path.size() > 5 && path.ends_with(".json")) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{"cannot read " + path + ": check the path"};
    std::stringstream text;
    text << in.rdbuf();
    auto file = parseCalibrationFile(text.str(), fileName(path));
    if (!file) return file.error();
    return outcomeFromCalibrationFile(*file, path);
  }
  AutocalRunOptions options;
  options.progress = progress;
  auto report = autocalibrateRecording(path, options);
  if (!report) return report.error();
  return outcomeFromReport(*report);
}

Result<CalibrationFile> makeCombinedCalibrationFile(const SensorIdentity& sensor,
                                                    const FitResult& fit, const RecordingBase& base,
                                                    std::span<const Observation> desk,
                                                    const std::string& desk_input) {
  std::vector<Observation> observations = base.bouts;
  moveToReferenceTemperature(base, observations, /*to_reference=*/false);
  observations.insert(observations.end(), desk.begin(), desk.end());  // already as read
  auto file = makeCalibrationFile(sensor, fit, observations);
  if (!file) return file.error();
  file->sources.push_back({"free-living", base.label, base.bouts.size(), base.hours});
  file->sources.push_back({"desk", desk_input, desk.size(), 0.0});
  if (base.has_temperature)
    file->temperature = TemperatureTerm{base.k_g_per_c, base.reference_c, base.k_stderr_g_per_c};
  return file;
}

}  // namespace icocal
