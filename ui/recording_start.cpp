#include "ui/recording_start.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/model/autocal_fit.hpp"
#include "core/model/design.hpp"

namespace icocal::ui {

namespace {

std::string fixedText(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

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

/// Corrects each bout to the reference temperature: v + K (T − T0).
void correctTemperature(RecordingBase& base) {
  if (!base.has_temperature) return;
  for (Observation& o : base.bouts) {
    if (!std::isfinite(o.temperature)) continue;
    o.mean += base.k_g_per_c * (o.temperature - base.reference_c);
  }
}

std::string summaryOf(const RecordingBase& base) {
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

/// The rest of a base once its bouts and temperature term are in: the bouts corrected to
/// T0, the design's D-efficiency, the desk top-up and the summary.
void completeBase(RecordingOutcome& out) {
  RecordingBase& b = out.base;
  correctTemperature(b);
  std::vector<Vec3> directions;
  for (const Observation& o : b.bouts) directions.push_back(o.mean);
  const DeskTopUp top_up = suggestDeskTopUp(directions);
  b.d_efficiency = top_up.d_free_living;
  b.top_up_targets = topUpTargets(top_up);
  out.summary = summaryOf(b);
}

}  // namespace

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
  b.hours = static_cast<double>(report.counts.epochs) * report.epoch_s / 3600.0;
  b.bouts = epochsToObservations(report.epochs, report.epoch_s);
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
  if (file.observations.empty())
    return Error{"cannot start from " + fileName(path) + ": it holds no still bouts"};
  RecordingOutcome out;
  RecordingBase& b = out.base;
  b.label = fileName(path);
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

RecordingStart::~RecordingStart() {
  cancel();
  if (worker_.joinable()) worker_.join();
}

Status RecordingStart::start(const std::string& path) {
  if (running()) return Error{"a recording is being read already (" + fileName(path_) + ")"};
  if (worker_.joinable()) worker_.join();
  path_ = path;
  done_ = std::make_shared<std::atomic<bool>>(false);
  cancel_ = std::make_shared<std::atomic<bool>>(false);
  progress_ = std::make_shared<std::atomic<double>>(0.0);
  auto result = std::make_shared<std::optional<Result<RecordingOutcome>>>();
  result_ = result;
  worker_ = std::thread([path, done = done_, cancel = cancel_, progress = progress_, result] {
    const bool calibration_file = path.size() > 5 && path.ends_with(".json");
    if (calibration_file) {
      std::ifstream in(path, std::ios::binary);
      if (!in) {
        *result = Error{"cannot read " + path + ": check the path"};
      } else {
        std::stringstream text;
        text << in.rdbuf();
        auto file = parseCalibrationFile(text.str(), fileName(path));
        *result =
            file ? outcomeFromCalibrationFile(*file, path) : Result<RecordingOutcome>(file.error());
      }
    } else {
      AutocalRunOptions options;
      options.progress = [cancel, progress](double f) {
        progress->store(f);
        return !cancel->load();
      };
      auto report = autocalibrateRecording(path, options);
      if (cancel->load())
        *result = Error{"cancelled: " + fileName(path) + " was not used"};
      else if (!report)
        *result = report.error();
      else
        *result = outcomeFromReport(*report);
    }
    done->store(true);
  });
  return Ok{};
}

std::optional<Result<RecordingOutcome>> RecordingStart::poll() {
  if (!worker_.joinable() || !done_->load()) return std::nullopt;
  worker_.join();
  auto answer = std::move(*result_);
  result_.reset();
  return answer;
}

}  // namespace icocal::ui
