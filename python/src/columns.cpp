#include "python/src/columns.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <vector>

namespace icocal::python {

void* remapBytes(void* old, std::size_t old_bytes, std::size_t new_bytes) {
  void* p = old ? ::mremap(old, old_bytes, new_bytes, MREMAP_MAYMOVE)
                : ::mmap(nullptr, new_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                         -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  ::madvise(p, new_bytes, MADV_HUGEPAGE);  // where the kernel offers it; harmless otherwise
  return p;
}

std::size_t trimmedBytes(void* data, std::size_t bytes, std::size_t used) {
  const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  const std::size_t keep = used ? (used + page - 1) / page * page : page;
  if (keep < bytes) ::munmap(static_cast<char*>(data) + keep, bytes - keep);
  return keep < bytes ? keep : bytes;
}

void unmapBytes(void* data, std::size_t bytes) {
  if (data) ::munmap(data, bytes);
}

Result<RecordingSummary> readColumns(RecordingReader& reader, RecordingColumns& out,
                                     const ReadProgress& progress) {
  const InputUnits units = reader.info().units;
  const bool in_g = units.sensitivity == 1.0 && units.zero.isZero();
  RecordingSummarizer summarizer;
  std::vector<Sample> block;
  std::uint64_t next_report = 0;
  constexpr std::uint64_t kReportBytes = std::uint64_t{4} << 20;
  while (reader.nextBlock(block)) {
    const std::size_t n = block.size();
    double* t = out.t.extend(n);
    double* x = out.x.extend(n);
    double* y = out.y.extend(n);
    double* z = out.z.extend(n);
    float* temperature = out.temperature.extend(n);
    std::uint32_t* flags = out.flags.extend(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Sample& s = block[i];
      summarizer.add(s.t);
      t[i] = s.t;
      if (in_g) {
        x[i] = s.axes[0], y[i] = s.axes[1], z[i] = s.axes[2];
      } else {
        const Vec3 g = units.toG(s);
        x[i] = g.x(), y[i] = g.y(), z[i] = g.z();
      }
      temperature[i] = s.temperature;
      flags[i] = s.flags;
    }
    if (progress && reader.bytesRead() >= next_report) {
      next_report = reader.bytesRead() + kReportBytes;
      const std::uint64_t total = reader.totalBytes();
      if (!progress(total ? double(reader.bytesRead()) / double(total) : 0.0))
        return Error{reader.path() + ": reading cancelled by the progress callback"};
    }
  }
  if (reader.readError()) return *reader.readError();
  if (progress) progress(1.0);
  return summarizer.finish(reader);
}

}  // namespace icocal::python
