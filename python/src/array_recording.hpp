// A recording whose samples are NumPy arrays in memory (icocal.read's data, or the caller's):
// a FormatReader, so the engine takes it as it takes a file (autocal, calibrate, apply).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/files/recording.hpp"

namespace icocal::python {

namespace py = pybind11;

/// The arrays of a data dict: t (s), x, y, z (g), optional temperature (°C, NaN unknown) and
/// flags, converted to the engine's types once (a copy only when the dtype differs).
struct SampleArrays {
  py::array_t<double, py::array::c_style | py::array::forcecast> t, x, y, z;
  py::array_t<float, py::array::c_style | py::array::forcecast> temperature;  ///< may be empty
  py::array_t<std::uint32_t, py::array::c_style | py::array::forcecast> flags;  ///< may be empty
  bool has_temperature = false, has_flags = false;
  std::size_t size = 0;

  /// From a dict (or anything with __getitem__ and __contains__: a pandas DataFrame's columns
  /// work too when t is a column). Raises ValueError naming a missing or mis-sized column.
  static SampleArrays fromData(py::handle data);
};

/// A RecordingReader over the arrays (they must outlive it). `range_g` is the sensor's range
/// (samples at it are saturated; INFINITY unknown). Its path() is "(data)"; times are taken
/// for Unix time when the first is after 2000-01-01.
RecordingReader arrayRecording(const SampleArrays& arrays, double range_g);

/// Is `object` a path (str or os.PathLike) rather than data?
bool isPath(py::handle object);

}  // namespace icocal::python
