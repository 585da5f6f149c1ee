// libFuzzer target for RecordingReader: arbitrary bytes as a recording file (in a memfd).
// Invariants: never a crash or sanitizer report; every sample returned is finite; counts and
// progress are consistent; a refusal has a message.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/files/recording.hpp"
#include "tests/fuzz/memory_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = icocal::fuzz::memoryFile("fuzz_recording", data, size);
  {
    auto reader = icocal::RecordingReader::open(icocal::fuzz::pathOf(fd));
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
