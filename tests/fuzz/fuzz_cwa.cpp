// libFuzzer target for the .cwa reader: arbitrary bytes as a .cwa file (in a memfd), read with
// and without the gyroscope. Invariants: never a crash or sanitizer report; a refusal has a
// message; every sample is finite with a temperature; times rise within a segment; counts and
// progress are consistent. Seeds (tests/fuzz/seeds/cwa): the header and first blocks of the
// shared AX3/AX6 sample files, and a truncated tail.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/files/cwa_reader.hpp"
#include "tests/fuzz/memory_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = icocal::fuzz::memoryFile("fuzz_cwa", data, size);
  for (const bool gyro : {false, true}) {
    icocal::ReaderOptions options;
    options.keep_gyroscope = gyro;
    auto reader = icocal::CwaReader::open(icocal::fuzz::pathOf(fd), options);
    if (!reader.ok()) {
      if (reader.error().message.empty()) std::abort();
      continue;
    }
    icocal::CwaReader& r = **reader;
    std::vector<icocal::Sample> block;
    std::uint64_t samples = 0;
    while (r.readBlock(block)) {
      if (block.empty() || block.size() > 120) std::abort();
      if (!r.gyro().empty() && r.gyro().size() != block.size()) std::abort();
      if (!gyro && !r.gyro().empty()) std::abort();
      for (std::size_t i = 0; i < block.size(); ++i) {
        const icocal::Sample& s = block[i];
        if (!s.finite() || std::isnan(s.temperature)) std::abort();
        if (i > 0 && !(s.t > block[i - 1].t)) std::abort();
        if (i > 0 && s.afterGap()) std::abort();
      }
      for (const auto& g : r.gyro())
        if (!std::isfinite(g[0]) || !std::isfinite(g[1]) || !std::isfinite(g[2])) std::abort();
      samples += block.size();
    }
    const icocal::ReadCounts& c = r.counts();
    if (r.readError() || c.samples != samples || c.bytes_read != size) std::abort();
    if (c.damaged.size() > icocal::ReadCounts::kKeptEntries || c.damaged.size() > c.damaged_blocks)
      std::abort();
    if (c.gap_list.size() > icocal::ReadCounts::kKeptEntries || c.gap_list.size() > c.gaps)
      std::abort();
    for (const auto& d : c.damaged)
      if (d.reason.empty() || d.offset >= size) std::abort();
  }
  ::close(fd);
  return 0;
}
