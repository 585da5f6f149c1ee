// Throughput of `icocal apply` (read a recording, calibrate every sample, write CSV) beside
// `wc -l` on the same file. Figures: docs/calibration-file.md.
//   bench_apply [--benchmark_filter=...]    (ICOCAL_BENCH_MB sets the file size, default 200)
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/recording.hpp"

namespace icocal {
namespace {

std::string benchDir() {
  const char* t = std::getenv("TMPDIR");
  return std::string(t && *t ? t : "/tmp") + "/";
}

// A recording of about `megabytes` MB, written once (kept in $TMPDIR for later runs): a 100 Hz
// ADXL345 stream in counts, `t,x,y,z,temperature` ("12.34,-15,3,260,23.5"): the common case. With
// `in_g`, the imu_tk-like form with the axes in g to 6 decimals.
const std::string& recordingFile(bool in_g) {
  static std::string paths[2];
  std::string& path = paths[in_g ? 1 : 0];
  if (!path.empty()) return path;
  const char* mb_env = std::getenv("ICOCAL_BENCH_MB");
  const double megabytes = mb_env ? std::atof(mb_env) : 200.0;
  path = benchDir() + (in_g ? "icocal_bench_g.csv" : "icocal_bench_counts.csv");
  if (FILE* existing = std::fopen(path.c_str(), "rb")) {  // made by an earlier run: reuse it
    std::fseek(existing, 0, SEEK_END);
    const double size = double(std::ftell(existing));
    std::fclose(existing);
    if (size >= megabytes * 1e6 && size < megabytes * 1e6 + 100) return path;
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::fputs("t,x,y,z,temperature\n", f);
  std::uint64_t bytes = 0;
  for (long i = 0; bytes < std::uint64_t(megabytes * 1e6); ++i) {
    const double t = i * 0.01;
    const double gx = std::sin(t * 0.1), gy = std::cos(t * 0.1) * 0.6, gz = 0.8;
    int n;
    if (in_g)
      n = std::fprintf(f, "%.2f,%.6f,%.6f,%.6f,%.1f\n", t, gx + 0.004 * noise(rng),
                       gy + 0.004 * noise(rng), gz + 0.004 * noise(rng), 23.5);
    else
      n = std::fprintf(f, "%.2f,%ld,%ld,%ld,%.1f\n", t, std::lround(256 * gx + noise(rng)),
                       std::lround(256 * gy + noise(rng)), std::lround(256 * gz + noise(rng)),
                       23.5);
    bytes += std::uint64_t(n);
  }
  std::fclose(f);
  return path;
}

CalibrationFile benchCalibration(bool in_g) {
  CalibrationFile c;
  c.sensor.input.sensitivity = in_g ? 1.0 : 256.0;
  c.fit.calibration.S << 1.0123, 0.0021, -0.0012, 0.0021, 0.9876, 0.0034, -0.0012, 0.0034, 1.0045;
  c.fit.calibration.O << 0.0312, -0.0153, 0.1204;
  return c;
}

std::uint64_t fileSize(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  std::fseek(f, 0, SEEK_END);
  const long n = std::ftell(f);
  std::fclose(f);
  return std::uint64_t(n);
}

// `wc -l FILE` itself, run as a process.
void BM_WcL(benchmark::State& state) {
  const std::string& path = recordingFile(state.range(0) != 0);
  const std::string cmd = "wc -l " + path + " > /dev/null";
  for (auto _ : state)
    if (std::system(cmd.c_str()) != 0) state.SkipWithError("wc -l failed");
  state.SetBytesProcessed(std::int64_t(state.iterations() * fileSize(path)));
}
BENCHMARK(BM_WcL)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// What wc -l does, in process: 1 MiB reads and memchr for line ends.
void BM_CountLinesMemchr(benchmark::State& state) {
  const std::string& path = recordingFile(state.range(0) != 0);
  std::vector<char> buf(1 << 20);
  for (auto _ : state) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    std::uint64_t lines = 0;
    ssize_t n;
    while ((n = ::read(fd, buf.data(), buf.size())) > 0) {
      const char* p = buf.data();
      const char* end = p + n;
      while ((p = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p))))) {
        ++lines;
        ++p;
      }
    }
    ::close(fd);
    benchmark::DoNotOptimize(lines);
  }
  state.SetBytesProcessed(std::int64_t(state.iterations() * fileSize(path)));
}
BENCHMARK(BM_CountLinesMemchr)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// RecordingReader alone: parse every sample.
void BM_ReadRecording(benchmark::State& state) {
  const std::string& path = recordingFile(state.range(0) != 0);
  double sum = 0;
  for (auto _ : state) {
    auto r = RecordingReader::open(path);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    Sample s;
    while (r->next(s)) sum += s.axes[2];
  }
  benchmark::DoNotOptimize(sum);
  state.SetBytesProcessed(std::int64_t(state.iterations() * fileSize(path)));
}
BENCHMARK(BM_ReadRecording)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// `icocal apply`'s work: read, calibrate, write the calibrated CSV to a file. Bytes processed
// are input plus output, the figure the 200 MB/s requirement is about.
void BM_ApplyCalibration(benchmark::State& state) {
  const bool in_g = state.range(0) != 0;
  const std::string& path = recordingFile(in_g);
  const std::string out = benchDir() + "icocal_bench_out.csv";
  const CalibrationFile cal = benchCalibration(in_g);
  std::uint64_t in_bytes = 0, out_bytes = 0;
  double critical_cpu_s = 0.0, total_cpu_s = 0.0;
  for (auto _ : state) {
    auto r = RecordingReader::open(path);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    auto summary = applyCalibrationToRecording(cal, *r, out);
    if (!summary) {
      state.SkipWithError(summary.error().message.c_str());
      return;
    }
    in_bytes += summary->bytes_in;
    out_bytes += summary->bytes_out;
    critical_cpu_s += std::max(summary->read_cpu_s, summary->write_cpu_s);
    total_cpu_s += summary->read_cpu_s + summary->write_cpu_s;
  }
  // Input MB per second of the busier thread's CPU time: the wall-clock rate with two free
  // cores (the machine is shared, so wall time alone says more about the load than the code).
  state.counters["in_MB/s_2cores"] = double(in_bytes) / 1e6 / critical_cpu_s;
  state.counters["in_MB/s_per_cpu_s"] = double(in_bytes) / 1e6 / total_cpu_s;
  state.SetBytesProcessed(std::int64_t(in_bytes + out_bytes));
  state.counters["in+out_MB/s"] =
      benchmark::Counter(double(in_bytes + out_bytes) / 1e6, benchmark::Counter::kIsRate);
  state.counters["in_MB/s"] =
      benchmark::Counter(double(in_bytes) / 1e6, benchmark::Counter::kIsRate);
  state.counters["out_MB/s"] =
      benchmark::Counter(double(out_bytes) / 1e6, benchmark::Counter::kIsRate);
  std::remove(out.c_str());
}
BENCHMARK(BM_ApplyCalibration)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace icocal

BENCHMARK_MAIN();
