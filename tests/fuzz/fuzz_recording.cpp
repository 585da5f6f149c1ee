// libFuzzer target for RecordingReader: arbitrary bytes as a recording file (in a memfd).
// Invariants: never a crash or sanitizer report; every sample returned is finite; counts and
// progress are consistent; a refusal has a message.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/files/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("fuzz_recording", MFD_CLOEXEC);
  if (fd < 0) std::abort();
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n <= 0) std::abort();
    done += std::size_t(n);
  }
  {
    auto reader = icocal::RecordingReader::open("/proc/self/fd/" + std::to_string(fd));
    if (!reader.ok()) {
      if (reader.error().message.empty()) std::abort();
    } else {
      icocal::Sample s;
      std::size_t samples = 0;
      while (reader->next(s)) {
        if (!s.finite()) std::abort();
        ++samples;
      }
      if (samples != reader->samplesRead()) std::abort();
      if (reader->malformedRows().size() > icocal::RecordingReader::kKeptMalformedRows ||
          reader->malformedRows().size() > reader->malformedCount())
        std::abort();
      if (reader->readError() || reader->bytesRead() != size) std::abort();
    }
  }
  ::close(fd);
  return 0;
}
