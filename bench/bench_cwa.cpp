// Decoding speed and memory of the .cwa reader on a generated 7-day, 100 Hz AX3 packed file
// (≈ 60.5 M samples, ≈ 258 MB, written once with CwaWriter and kept in $TMPDIR), beside
// reading the same file as `cat FILE > /dev/null` does. Figures: docs/recordings.md.
//   bench_cwa [--benchmark_filter=...]   (ICOCAL_BENCH_CWA_DAYS sets the length, default 7)
// Counters: samples/s (items_per_second, on CPU time), MB/s, and peak_rss_MB of the process
// (getrusage) after the run.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/files/cwa_reader.hpp"
#include "core/files/cwa_writer.hpp"

namespace icocal {
namespace {

double peakRssMb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

double days() {
  const char* d = std::getenv("ICOCAL_BENCH_CWA_DAYS");
  return d ? std::atof(d) : 7.0;
}

// The file: a wrist on a person, more or less: gravity turning slowly, movement and sensor
// noise (xorshift, cheap enough for 60 M samples), the real rate 0.9 % under the nominal one,
// temperature drifting over the day.
const std::string& cwaFile() {
  static std::string path;
  if (!path.empty()) return path;
  const char* t = std::getenv("TMPDIR");
  const std::uint64_t samples = std::uint64_t(days() * 86400 * 100);
  path = std::string(t && *t ? t : "/tmp") + "/icocal_bench_" + std::to_string(samples) + ".cwa";
  const std::uint64_t blocks = (samples + 119) / 120;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && std::uint64_t(st.st_size) == 1024 + 512 * blocks)
    return path;  // made by an earlier run
  std::fprintf(stderr, "bench_cwa: writing %s (%llu samples)...\n", path.c_str(),
               static_cast<unsigned long long>(samples));
  CwaWriterOptions opt;
  opt.device_id = 4242;
  auto w = CwaWriter::create(path, opt);
  if (!w.ok()) {
    std::fprintf(stderr, "%s\n", w.error().message.c_str());
    std::abort();
  }
  std::uint64_t x = 88172645463325252ull;
  const auto noise = [&x] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return double(x >> 11) / double(1ull << 53) - 0.5;
  };
  Sample s;
  const double rate = 99.1, t0 = 1735689600.0;  // 2025-01-01
  for (std::uint64_t i = 0; i < samples; ++i) {
    const double ti = double(i) / rate;
    const double a = ti * 1e-3, b = ti * 7e-4;
    s.t = t0 + ti;
    s.axes = {std::cos(a) * std::cos(b) + 0.05 * noise(),
              std::sin(a) * std::cos(b) + 0.05 * noise(), std::sin(b) + 0.05 * noise()};
    s.temperature = float(28.0 + 3.0 * std::sin(ti * 7.27e-5));
    if (!(*w)->add(s).ok()) std::abort();
  }
  if (!(*w)->close().ok()) std::abort();
  return path;
}

void BM_CwaDecode(benchmark::State& state) {
  const std::string& path = cwaFile();
  std::uint64_t samples = 0, bytes = 0;
  double checksum = 0;
  for (auto _ : state) {
    auto r = CwaReader::open(path);
    if (!r.ok()) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    std::vector<Sample> block;
    while ((*r)->readBlock(block)) {
      samples += block.size();
      checksum += block.back().axes[0];
    }
    bytes += (*r)->counts().bytes_read;
    if ((*r)->counts().damaged_blocks != 0) state.SkipWithError("damaged blocks in the bench file");
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(std::int64_t(samples));
  state.SetBytesProcessed(std::int64_t(bytes));
  state.counters["peak_rss_MB"] = peakRssMb();
}
BENCHMARK(BM_CwaDecode)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// What `cat FILE > /dev/null` does: read(2) into one buffer (cat uses 128 KiB), nothing else.
void BM_CatFile(benchmark::State& state) {
  const std::string& path = cwaFile();
  std::vector<char> buf(std::size_t{128} << 10);
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    ssize_t n;
    while ((n = ::read(fd, buf.data(), buf.size())) > 0) bytes += std::uint64_t(n);
    ::close(fd);
  }
  state.SetBytesProcessed(std::int64_t(bytes));
}
BENCHMARK(BM_CatFile)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace icocal

BENCHMARK_MAIN();
