// libFuzzer: the session journal on arbitrary bytes. Reading it either fails with a message or
// gives entries that reopening replays into a session with finite poses; nothing crashes.
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/capture/journal.hpp"
#include "core/capture/session.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("fuzz_journal", MFD_CLOEXEC);
  if (fd < 0) std::abort();
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n <= 0) std::abort();
    done += static_cast<std::size_t>(n);
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  const auto contents = icocal::Journal::read(path);
  if (!contents) {
    if (contents.error().message.empty()) std::abort();
  } else {
    // Reopening appends to the file (cutting a truncated last line): the memfd takes that.
    auto session = icocal::Session::reopen(path);
    if (!session) {
      if (session.error().message.empty()) std::abort();
    } else {
      const icocal::SessionSnapshot snapshot = session->snapshot();
      if (snapshot.poses.size() > contents->entries.size()) std::abort();
      for (const icocal::PoseReport& pose : snapshot.poses)
        if (!pose.observation.mean.allFinite()) std::abort();
    }
  }
  ::close(fd);
  return 0;
}
