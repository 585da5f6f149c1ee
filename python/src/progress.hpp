// A Python progress callback, called from C++ code that runs without the GIL.
#pragma once

#include <exception>

#include <pybind11/pybind11.h>

namespace icocal::python {

namespace py = pybind11;

/// Wraps `callback(fraction)` (None: no callback). Called without the GIL, it takes it for the
/// call; a callback that returns False, or raises, cancels the work, and rethrow() re-raises
/// what it raised. Ctrl-C (a pending KeyboardInterrupt) cancels too.
class PythonProgress {
 public:
  explicit PythonProgress(py::object callback) : callback_(std::move(callback)) {}
  ~PythonProgress() {
    py::gil_scoped_acquire gil;
    callback_ = py::object();
  }
  bool operator()(double fraction) {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (callback_.is_none()) return true;
      py::object r = callback_(fraction);
      return r.is_none() || r.cast<bool>();
    } catch (...) {
      raised_ = std::current_exception();
      return false;
    }
  }
  /// Re-raises what the callback raised, if it did (call with the GIL held).
  void rethrow() {
    if (raised_) std::rethrow_exception(std::exchange(raised_, nullptr));
  }

 private:
  py::object callback_;
  std::exception_ptr raised_;
};

}  // namespace icocal::python
