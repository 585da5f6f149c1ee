#include "python/src/array_recording.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace icocal::python {
namespace {

class ArrayFormatReader final : public FormatReader {
 public:
  ArrayFormatReader(const SampleArrays& a, double range_g)
      : t_(a.t.data()),
        x_(a.x.data()),
        y_(a.y.data()),
        z_(a.z.data()),
        temperature_(a.has_temperature ? a.temperature.data() : nullptr),
        flags_(a.has_flags ? a.flags.data() : nullptr),
        n_(a.size) {
    info_.format = RecordingFormat::kCsv;
    info_.description = "arrays in memory (t in s, x, y, z in g)";
    info_.axes_in_g = true;
    info_.range_g = range_g;
    info_.units.range_g = range_g;
    info_.unix_time = n_ > 0 && t_[0] > 946684800.0;  // after 2000-01-01: Unix time
    if (temperature_) info_.has_temperature = std::any_of(temperature_, temperature_ + n_, [](float v) {
      return !std::isnan(v);
    });
    counts_.total_bytes = n_ * kBytesPerSample;
  }

  bool readBlock(std::vector<Sample>& out) override {
    out.clear();
    const std::size_t end = std::min(n_, next_ + kBlock);
    for (std::size_t i = next_; i < end; ++i) {
      Sample s;
      s.t = t_[i];
      s.axes = {x_[i], y_[i], z_[i]};
      if (temperature_) {
        s.temperature = temperature_[i];
        if (!std::isnan(s.temperature)) noteTemperature(s.temperature);
      }
      if (flags_) s.flags = flags_[i];
      out.push_back(s);
    }
    counts_.samples += end - next_;
    next_ = end;
    counts_.bytes_read = next_ * kBytesPerSample;
    return !out.empty();
  }

 private:
  static constexpr std::size_t kBlock = 4096;
  static constexpr std::size_t kBytesPerSample = 40;  ///< for progress only
  const double *t_, *x_, *y_, *z_;
  const float* temperature_;
  const std::uint32_t* flags_;
  std::size_t n_, next_ = 0;
};

}  // namespace

SampleArrays SampleArrays::fromData(py::handle data) {
  const auto has = [&](const char* key) {
    return data.attr("__contains__")(key).cast<bool>();
  };
  SampleArrays a;
  const char* required[] = {"t", "x", "y", "z"};
  for (const char* key : required)
    if (!has(key))
      throw py::value_error(std::string("data has no '") + key +
                            "' column: give the dict icocal.read returns (t in s, x, y, z in g)");
  a.t = decltype(a.t)::ensure(data[py::str("t")]);
  a.x = decltype(a.x)::ensure(data[py::str("x")]);
  a.y = decltype(a.y)::ensure(data[py::str("y")]);
  a.z = decltype(a.z)::ensure(data[py::str("z")]);
  if (!a.t || !a.x || !a.y || !a.z) {
    PyErr_Clear();
    throw py::value_error("data: t, x, y and z must be arrays of numbers");
  }
  a.has_temperature = has("temperature");
  a.has_flags = has("flags");
  if (a.has_temperature) a.temperature = decltype(a.temperature)::ensure(data[py::str("temperature")]);
  if (a.has_flags) a.flags = decltype(a.flags)::ensure(data[py::str("flags")]);
  if ((a.has_temperature && !a.temperature) || (a.has_flags && !a.flags)) {
    PyErr_Clear();
    throw py::value_error("data: temperature and flags must be arrays of numbers");
  }
  a.size = static_cast<std::size_t>(a.t.size());
  const auto check = [&](const py::array& column, const char* key, bool present) {
    if (!present) return;
    if (column.ndim() != 1 || static_cast<std::size_t>(column.size()) != a.size)
      throw py::value_error(std::string("data: '") + key + "' has " +
                            std::to_string(column.size()) + " values, 't' has " +
                            std::to_string(a.size) + ": every column needs one per sample");
  };
  check(a.t, "t", true);
  check(a.x, "x", true);
  check(a.y, "y", true);
  check(a.z, "z", true);
  check(a.temperature, "temperature", a.has_temperature);
  check(a.flags, "flags", a.has_flags);
  return a;
}

RecordingReader arrayRecording(const SampleArrays& arrays, double range_g) {
  if (std::isnan(range_g)) range_g = INFINITY;  // not given: no range
  return RecordingReader(std::make_unique<ArrayFormatReader>(arrays, range_g), "(data)");
}

bool isPath(py::handle object) {
  return py::isinstance<py::str>(object) ||
         py::hasattr(object, "__fspath__");
}

}  // namespace icocal::python
