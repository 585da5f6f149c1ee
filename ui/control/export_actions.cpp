#include "ui/control/export_actions.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/recording_base.hpp"
#include "core/files/report.hpp"

namespace icocal::ui {

std::string defaultExportStem(const SensorIdentity& device, const std::string& date_iso) {
  auto clean = [](const std::string& s) {
    std::string out;
    for (char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (std::isalnum(u) || c == '-')
        out.push_back(c);
      else if (!out.empty() && out.back() != '-')
        out.push_back('-');
    }
    while (!out.empty() && out.back() == '-') out.pop_back();
    while (!out.empty() && out.front() == '-') out.erase(out.begin());
    return out;
  };
  std::string stem = clean(device.name.empty() ? device.transport : device.name);
  if (stem.empty()) stem = "sensor";
  if (const std::string serial = clean(device.serial); !serial.empty()) stem += "_" + serial;
  if (!date_iso.empty()) stem += "_" + date_iso;
  return stem;
}

Result<CalibrationFile> sessionCalibrationFile(Session& session, const GravitySetting& gravity) {
  const SessionSnapshot& s = session.snapshot();
  if (!s.fit)
    return Error{"nothing to save yet: " + (s.no_fit_reason.empty()
                                                ? std::string("capture at least 9 poses")
                                                : s.no_fit_reason)};
  // Started from a recording: the file keeps its bouts as read, with its temperature term.
  const auto& recording = session.recording();
  auto file = recording
                  ? makeCombinedCalibrationFile(session.device(), *s.fit, *recording,
                                                session.observations(), session.device().serial)
                  : makeCalibrationFile(session.device(), *s.fit, session.observations());
  if (!file) return Error{"cannot save: " + file.error().message};
  file->gravity = gravity;  // the output stays in units of this local g, as `icocal calibrate`'s
  return file;
}

namespace {

Status writeExport(Session& session, const std::string& path, ExportFormat format,
                   const ReportRecord& record, const GravitySetting& gravity) {
  auto file = sessionCalibrationFile(session, gravity);
  if (!file) return file.error();
  if (format == ExportFormat::kCalibrationFile) return writeCalibrationFile(path, *file);
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string text = format == ExportFormat::kCHeader ? calibrationCHeader(*file)
                           : format == ExportFormat::kReport
                               ? calibrationReportHtml(*file, name, {}, record)
                               : observationsCsv(*file);
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc | std::ios::binary);
    if (!out) return Error{"cannot write " + path + ": check the directory exists and is writable"};
    out << text;
    if (!out.flush()) return Error{"cannot write " + path + ": disk full?"};
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) return Error{"cannot write " + path + ": " + ec.message()};
  return Ok{};
}

}  // namespace

Status exportSession(Session& session, const std::string& path, ExportFormat format,
                     AppState& state) {
  Status st = writeExport(session, path, format, state.report_record, state.gravity);
  if (st) {
    state.export_ok = true;
    state.export_message = "Saved " + path;
  } else {
    state.export_ok = false;
    state.export_message = st.error().message;
  }
  return st;
}

Status loadCalibration(const std::string& path, AppState& state) {
  auto file = readCalibrationFile(path);
  if (!file) {
    state.loaded.reset();
    return file.error();
  }
  state.loaded = LoadedCalibration{path, std::move(*file)};
  return Ok{};
}

void saveSession(Session& session, const std::string& typed, ExportFormat format, AppState& state) {
  std::error_code ec;
  std::filesystem::path path = typed;
  if (path.is_relative()) path = std::filesystem::absolute(path, ec);
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const Status st = exportSession(session, path.string(), format, state);
  if (!st) return;  // the Export panel shows why
  state.last_saved_path = path.string();
  state.export_directory = path.parent_path().string();
  state.settings.export_directory = state.export_directory;
  if (format == ExportFormat::kCalibrationFile) {
    state.verify_path = path.string();
    ++state.verify_path_revision;
  }
  state.say("Saved " + path.string(), 6.0);
}

void verifyCalibration(const std::string& path, AppState& state) {
  if (auto st = loadCalibration(path, state); !st) {
    state.load_message = st.error().message;
    return;
  }
  state.load_message.clear();
  state.say("Loaded " + path + ": hold the sensor still, |a| should read 1.000 g", 6.0);
}

}  // namespace icocal::ui
