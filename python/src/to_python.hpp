// JSON documents (the CLI's --json output, the calibration file) as Python objects, and back:
// the module's dicts are built by the same functions as the CLI's JSON, then converted here.
#pragma once

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

namespace icocal::python {

namespace py = pybind11;

/// A JSON value as the Python object json.loads would give (dicts keep the document's order).
template <class Json>
py::object toPython(const Json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.template get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.template get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.template get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: {
      // The CLI prints a non-finite number as null (nlohmann's dump); so does the module.
      const double v = j.template get<double>();
      return std::isfinite(v) ? py::object(py::float_(v)) : py::object(py::none());
    }
    case nlohmann::json::value_t::string:
      return py::str(j.template get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const auto& e : j) list.append(toPython(e));
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [k, v] : j.items()) dict[py::str(k)] = toPython(v);
      return dict;
    }
    case nlohmann::json::value_t::binary:
      break;
  }
  return py::none();
}

/// A Python object (dict, list, str, int, float, bool, None; NumPy scalars through float/int)
/// as JSON, for write_calibration. Raises TypeError naming the key path for anything else.
nlohmann::ordered_json fromPython(py::handle object, const std::string& where = "");

}  // namespace icocal::python
