// The module's exceptions: icocal.Error and its subclasses FileError (cannot open or read a
// path), FormatError (a file whose content is not what icocal reads) and DesignError (poses that
// cannot identify the model), each carrying the CLI's message.
#pragma once

#include <stdexcept>
#include <string>

#include <pybind11/pybind11.h>

#include "core/model/result.hpp"

namespace icocal::python {

struct IcocalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct FileError : IcocalError {
  using IcocalError::IcocalError;
};
struct FormatError : IcocalError {
  using IcocalError::IcocalError;
};
struct DesignError : IcocalError {
  using IcocalError::IcocalError;
};

/// Registers icocal.Error, FileError, FormatError and DesignError on the module.
void registerErrors(pybind11::module_& m);

/// A refusal to open `path`: FileError when the path cannot be opened as a file (missing, a
/// directory, no permission), FormatError otherwise (the file is there, its content is not a
/// recording or calibration file). The message is the one the CLI prints.
[[noreturn]] void throwOpenError(const std::string& path, const Error& error);

}  // namespace icocal::python
