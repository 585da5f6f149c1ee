#include "python/src/to_python.hpp"

#include <string>

namespace icocal::python {

nlohmann::ordered_json fromPython(py::handle o, const std::string& where) {
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) return o.cast<std::int64_t>();
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (auto [k, v] : o.cast<py::dict>()) {
      const std::string key = py::str(k).cast<std::string>();
      j[key] = fromPython(v, where.empty() ? key : where + "." + key);
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o) || py::hasattr(o, "tolist")) {
    py::object seq = py::hasattr(o, "tolist") ? o.attr("tolist")() : py::reinterpret_borrow<py::object>(o);
    if (!py::isinstance<py::list>(seq) && !py::isinstance<py::tuple>(seq))
      return fromPython(seq, where);  // a NumPy scalar's tolist() is a Python number
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    std::size_t i = 0;
    for (py::handle e : seq) j.push_back(fromPython(e, where + "[" + std::to_string(i++) + "]"));
    return j;
  }
  throw py::type_error("calibration: " + (where.empty() ? std::string("the value") : where) +
                       " is a " + std::string(py::str(o.get_type().attr("__name__"))) +
                       ", not a JSON value (dict, list, str, number, bool or None)");
}

}  // namespace icocal::python
