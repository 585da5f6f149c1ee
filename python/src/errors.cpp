#include "python/src/errors.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace icocal::python {

namespace py = pybind11;

void registerErrors(py::module_& m) {
  // Registered base first: pybind11 tries the most recently registered translator first, so
  // each subclass is raised as itself, not as icocal.Error.
  auto& error = py::register_exception<IcocalError>(m, "Error");
  error.doc() = "Any error icocal reports; the message is the one the command line prints.";
  auto& file = py::register_exception<FileError>(m, "FileError", error);
  file.doc() = "A path that cannot be opened or read (missing, a directory, no permission).";
  auto& format = py::register_exception<FormatError>(m, "FormatError", error);
  format.doc() = "A file whose content is not a recording (or calibration file) icocal reads.";
  auto& design = py::register_exception<DesignError>(m, "DesignError", error);
  design.doc() = "Poses (or still epochs) that cannot identify the calibration model.";
}

void throwOpenError(const std::string& path, const Error& error) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || S_ISDIR(st.st_mode)) throw FileError(error.message);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileError(error.message);
  ::close(fd);
  throw FormatError(error.message);
}

}  // namespace icocal::python
