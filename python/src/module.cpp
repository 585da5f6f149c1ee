// `icocal._native`: the engine of the icocal CLI for Python (docs/python.md). Every dict is
// built by the function that builds the CLI's --json output, then converted (to_python.hpp).
// The GIL is released while reading and fitting.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/files/design_json.hpp"
#include "core/files/recording_summary.hpp"
#include "python/src/columns.hpp"
#include "python/src/errors.hpp"
#include "python/src/progress.hpp"
#include "python/src/to_python.hpp"

namespace icocal::python {
namespace {

// A column's mapping, owned by the NumPy array made from it.
struct Mapping {
  void* data;
  std::size_t bytes;
};

template <class T>
py::array_t<T> ownedArray(Column<T>& column) {
  const std::size_t n = column.size();
  const auto [data, bytes] = column.release();
  py::capsule owner(new Mapping{data, bytes}, [](void* p) {
    auto* m = static_cast<Mapping*>(p);
    unmapBytes(m->data, m->bytes);
    delete m;
  });
  return py::array_t<T>({static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(T))},
                        data, owner);
}

ReaderOptions readerOptions(double rate_hz, const std::string& time_unit) {
  ReaderOptions options;
  if (!std::isnan(rate_hz) && !(rate_hz > 0 && std::isfinite(rate_hz)))
    throw py::value_error("rate must be a positive sample rate in Hz");
  options.rate_hz = rate_hz;
  const auto unit = parseTimeUnit(time_unit);
  if (!unit) throw py::value_error("time_unit takes s, ms, us or ns, not '" + time_unit + "'");
  options.time_unit = *unit;
  return options;
}

RecordingReader openRecording(const std::string& path, const ReaderOptions& options) {
  Result<RecordingReader> reader = Error{""};
  {
    py::gil_scoped_release release;
    reader = RecordingReader::open(path, options);
  }
  if (!reader) throwOpenError(path, reader.error());
  return std::move(*reader);
}

py::tuple readRecording(const std::string& path, double rate_hz, const std::string& time_unit,
               py::object progress) {
  RecordingReader reader = openRecording(path, readerOptions(rate_hz, time_unit));
  RecordingColumns columns;
  PythonProgress report(std::move(progress));
  Result<RecordingSummary> summary = Error{""};
  {
    py::gil_scoped_release release;
    summary = readColumns(reader, columns, [&report](double f) { return report(f); });
  }
  report.rethrow();
  if (!summary) throw FileError(summary.error().message);
  py::dict data;
  data["t"] = ownedArray(columns.t);
  data["x"] = ownedArray(columns.x);
  data["y"] = ownedArray(columns.y);
  data["z"] = ownedArray(columns.z);
  data["temperature"] = ownedArray(columns.temperature);
  data["flags"] = ownedArray(columns.flags);
  return py::make_tuple(data, toPython(recordingSummaryToJson(*summary)));
}

py::object inspectRecording(const std::string& path) {
  RecordingReader reader = openRecording(path, {});
  Result<RecordingSummary> summary = Error{""};
  {
    py::gil_scoped_release release;
    summary = summarizeRecording(reader);
  }
  if (!summary) throw FileError(summary.error().message);
  return toPython(recordingSummaryToJson(*summary));
}

}  // namespace

void addCalibrationFunctions(py::module_& m);

}  // namespace icocal::python

PYBIND11_MODULE(_native, m) {
  namespace py = pybind11;
  using namespace icocal::python;
  m.doc() = "The icocal engine (C++), as the icocal package calls it.";
  m.attr("__version__") = ICOCAL_VERSION;
  registerErrors(m);
  m.def("read", &readRecording, py::arg("path"), py::arg("rate") = NAN, py::arg("time_unit") = "auto",
        py::arg("progress") = py::none(),
        "Reads a recording into NumPy arrays: (data, info), info the keys of inspect --json.");
  m.def("inspect", &inspectRecording, py::arg("path"), "The keys of `icocal inspect --json`.");
  m.def(
      "design", [] { return toPython(icocal::icosahedronDesignToJson()); },
      "The keys of `icocal design --json`.");
  addCalibrationFunctions(m);
}
