// icocal.autocal, icocal.apply, icocal.read_calibration and icocal.write_calibration: the
// engine's functions on paths or on arrays, their results as the CLI's JSON dicts.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "core/files/autocal_run.hpp"
#include "core/files/calibrate_run.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "python/src/array_recording.hpp"
#include "python/src/errors.hpp"
#include "python/src/progress.hpp"
#include "python/src/to_python.hpp"

namespace icocal::python {
namespace {

// The record of a calibration: a path (read and checked as `icocal info` does) or a dict with
// the file's keys (checked the same way).
CalibrationFile calibrationArgument(py::handle calibration) {
  if (isPath(calibration)) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(calibration));
    Result<CalibrationFile> file = Error{""};
    {
      py::gil_scoped_release release;
      file = readCalibrationFile(path);
    }
    if (!file) {
      if (!py::module_::import("os").attr("path").attr("isfile")(path).cast<bool>())
        throw FileError(file.error().message);
      throw FormatError(file.error().message);
    }
    return std::move(*file);
  }
  if (!py::isinstance<py::dict>(calibration))
    throw py::type_error(
        "calibration: give a path to a *.icocal.json file or the dict read_calibration returns "
        "(or autocal's/calibrate's 'calibration')");
  if (calibration.cast<py::dict>().empty())
    throw FormatError("calibration: the dict is empty, not a calibration file");
  auto file = calibrationFileFromJson(fromPython(calibration), "calibration");
  if (!file) throw FormatError(file.error().message);
  return std::move(*file);
}

py::object readCalibration(const std::string& path) {
  const CalibrationFile file = calibrationArgument(py::str(path));
  return toPython(calibrationFileToJson(file));
}

void writeCalibration(py::handle calibration, const std::string& path) {
  const CalibrationFile file = calibrationArgument(calibration);
  Status st = Ok{};
  {
    py::gil_scoped_release release;
    st = writeCalibrationFile(path, file);
  }
  if (!st) throw FileError(st.error().message);
}

// A recording to work on: the file at a path, or the arrays of a data dict.
struct RecordingArgument {
  std::optional<SampleArrays> arrays;
  std::optional<RecordingReader> reader;
};

RecordingArgument recordingArgument(py::handle path_or_data, double range_g) {
  RecordingArgument r;
  if (isPath(path_or_data)) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(path_or_data));
    Result<RecordingReader> reader = Error{""};
    {
      py::gil_scoped_release release;
      reader = RecordingReader::open(path);
    }
    if (!reader) throwOpenError(path, reader.error());
    r.reader.emplace(std::move(*reader));
  } else {
    r.arrays = SampleArrays::fromData(path_or_data);
    r.reader.emplace(arrayRecording(*r.arrays, range_g));
  }
  return r;
}

py::object autocal(py::handle path_or_data, const std::string& temperature, double epoch_s,
                   double max_sd_mg, const std::string& model, double gravity, double scale,
                   std::vector<double> zero, double range_g, py::object progress) {
  AutocalFlags flags;
  flags.temperature = temperature;
  flags.epoch_s = epoch_s;
  flags.max_sd_mg = max_sd_mg;
  flags.model = model;
  flags.gravity = gravity;
  flags.scale = scale;
  flags.zero = std::move(zero);
  flags.range_g = range_g;
  auto options = autocalRunOptions(flags);
  if (!options) throw py::value_error(options.error().message);
  RecordingArgument input = recordingArgument(path_or_data, range_g);
  PythonProgress report_progress(std::move(progress));
  options->progress = [&report_progress](double f) { return report_progress(f); };
  Result<AutocalReport> report = Error{""};
  {
    py::gil_scoped_release release;
    report = autocalibrateRecording(*input.reader, *options);
  }
  report_progress.rethrow();
  if (!report) throw FileError(report.error().message);
  py::dict out(toPython(autocalReportToJson(*report)));
  // What `--out` would write (marked failed when the verdict failed), for apply/write.
  auto file = autocalCalibrationFile(*report);
  out["calibration"] = file ? toPython(calibrationFileToJson(*file)) : py::none();
  return out;
}

py::object calibrate(py::handle path_or_data, const CalibrateFlags& flags) {
  RecordingArgument input;
  CalibrateRefusal why = CalibrateRefusal::kFile;
  Result<CalibrateRun> run = Error{""};
  if (isPath(path_or_data)) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(path_or_data));
    {
      py::gil_scoped_release release;
      run = calibrateRecording(path, flags, &why);
    }
    if (!run && why == CalibrateRefusal::kFile) {
      // Which file: the recording (missing or not a recording), or --prior/--cal's.
      auto reader = RecordingReader::open(path);
      if (!reader) throwOpenError(path, reader.error());
    }
  } else {
    input.arrays = SampleArrays::fromData(path_or_data);
    input.reader.emplace(arrayRecording(*input.arrays, flags.range_g));
    py::gil_scoped_release release;
    run = calibrateRecording(*input.reader, flags, &why);
  }
  if (!run) {
    if (why == CalibrateRefusal::kOptions) throw py::value_error(run.error().message);
    throw FileError(run.error().message);
  }
  py::dict out(toPython(calibrateRunToJson(*run, flags)));
  if (!run->fit) throw DesignError(run->error);
  auto file = calibrateRunCalibrationFile(*run);
  out["calibration"] = file ? toPython(calibrationFileToJson(*file)) : py::none();
  return out;
}

py::dict apply(py::handle calibration, py::handle data, double temperature_c, bool allow_failed) {
  const CalibrationFile cal = calibrationArgument(calibration);
  const SampleArrays in = SampleArrays::fromData(data);
  CalibrationUse use;
  use.temperature_c = temperature_c;
  use.allow_failed = allow_failed;
  RecordingReader reader = arrayRecording(in, cal.sensor.input.range_g);
  if (auto fits = calibrationFitsInput(cal, reader, use); !fits)
    throw FormatError(fits.error().message);
  const std::size_t n = in.size;
  py::array_t<double> x(n), y(n), z(n);
  std::string refusal;
  {
    py::gil_scoped_release release;
    const double *vx = in.x.data(), *vy = in.y.data(), *vz = in.z.data();
    const float* temperature = in.has_temperature ? in.temperature.data() : nullptr;
    double *ax = x.mutable_data(), *ay = y.mutable_data(), *az = z.mutable_data();
    for (std::size_t i = 0; i < n; ++i) {
      double t = temperature ? double(temperature[i]) : NAN;
      if (std::isnan(t)) t = use.temperature_c;
      if (cal.temperature && std::isnan(t)) {
        refusal = "sample " + std::to_string(i + 1) +
                  " of (data) has no temperature, and the calibration's temperature term needs "
                  "one: give temperature=C to use for samples without one";
        break;
      }
      const Vec3 a = cal.calibratedFromG(Vec3(vx[i], vy[i], vz[i]), t);
      ax[i] = a.x(), ay[i] = a.y(), az[i] = a.z();
    }
  }
  if (!refusal.empty()) throw FormatError(refusal);
  py::dict out;
  out["t"] = in.t;
  out["x"] = x;
  out["y"] = y;
  out["z"] = z;
  if (in.has_temperature) out["temperature"] = in.temperature;
  if (in.has_flags) out["flags"] = in.flags;
  return out;
}

}  // namespace

void addCalibrationFunctions(py::module_& m) {
  m.def("read_calibration", &readCalibration, py::arg("path"));
  m.def("write_calibration", &writeCalibration, py::arg("calibration"), py::arg("path"));
  m.def("autocal", &autocal, py::arg("path_or_data"), py::arg("temperature") = "auto",
        py::arg("epoch") = EpochOptions{}.epoch_s,
        py::arg("max_sd") = EpochOptions{}.max_sd_g * 1000.0, py::arg("model") = "auto",
        py::arg("gravity") = NAN, py::arg("scale") = 1.0,
        py::arg("zero") = std::vector<double>{0.0}, py::arg("range") = INFINITY,
        py::arg("progress") = py::none());
  m.def(
      "calibrate",
      [](py::handle path_or_data, double scale, std::vector<double> zero, double range_g,
         double rate_hz, const std::string& time_unit, double hold_s, double window_s,
         double max_sd_mg, const std::string& method, const std::string& cal,
         const std::string& prior, const std::string& model, double gravity, double latitude,
         double altitude, double pose_error) {
        CalibrateFlags f;
        f.scale = scale;
        f.zero = std::move(zero);
        f.range_g = range_g;
        f.rate_hz = rate_hz;
        f.time_unit = time_unit;
        f.hold_s = hold_s;
        f.window_s = window_s;
        f.max_sd_mg = max_sd_mg;
        f.method = method;
        f.in_use = cal;
        f.prior = prior;
        f.verdict.model = model;
        f.verdict.gravity_m_s2 = gravity;
        f.verdict.latitude_deg = latitude;
        f.verdict.altitude_m = altitude;
        f.verdict.pose_error_mg = pose_error;
        return calibrate(path_or_data, f);
      },
      py::arg("path_or_data"), py::arg("scale"), py::arg("zero"), py::arg("range"),
      py::arg("rate"), py::arg("time_unit"), py::arg("hold"), py::arg("window"),
      py::arg("max_sd"), py::arg("method"), py::arg("cal"), py::arg("prior"), py::arg("model"),
      py::arg("gravity"), py::arg("latitude"), py::arg("altitude"), py::arg("pose_error"));
  m.def("apply", &apply, py::arg("calibration"), py::arg("data"), py::arg("temperature") = NAN,
        py::arg("allow_failed") = false);
}

}  // namespace icocal::python
