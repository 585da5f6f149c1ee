// The fuzz input as a file the readers open by path, as they open a user's: a memory file
// (memfd), named through /proc/self/fd.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace icocal::fuzz {

/// A memory file holding `size` bytes of `data`; aborts when it cannot be made (the fuzzer's
/// fault, not the input's).
inline int memoryFile(const char* name, const void* data, std::size_t size) {
  const int fd = ::memfd_create(name, MFD_CLOEXEC);
  if (fd < 0) std::abort();
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = ::write(fd, bytes + done, size - done);
    if (n <= 0) std::abort();
    done += static_cast<std::size_t>(n);
  }
  return fd;
}

/// The path that opens memory file `fd`.
inline std::string pathOf(int fd) {
  return "/proc/self/fd/" + std::to_string(fd);
}

}  // namespace icocal::fuzz
