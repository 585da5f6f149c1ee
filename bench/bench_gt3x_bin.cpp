// Decode speed of the ActiGraph .gt3x and GENEActiv .bin readers on files the benchmark writes
// once into $TMPDIR: 24 h at 100 Hz (8.64 M samples) of each kind. Figures: docs/recordings.md.
//   bench_gt3x_bin [--benchmark_filter=...]   (ICOCAL_BENCH_HOURS sets the length, default 24)
#include <benchmark/benchmark.h>
#include <zip.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/files/geneactiv_reader.hpp"
#include "core/files/gt3x_reader.hpp"

namespace icocal {
namespace {

constexpr int kRate = 100;

std::string benchDir() {
  const char* t = std::getenv("TMPDIR");
  return std::string(t && *t ? t : "/tmp") + "/";
}

long hours() {
  const char* h = std::getenv("ICOCAL_BENCH_HOURS");
  return h ? std::max(1L, std::atol(h)) : 24;
}

// Counts of a slowly turning wrist with noise, as a 12-bit range.
struct Motion {
  std::mt19937_64 rng{7};
  std::normal_distribution<double> noise{0.0, 3.0};
  int axis(long i, int a, double lsb) {
    const double t = double(i) / kRate;
    const double g[3] = {std::sin(t * 0.01), std::cos(t * 0.01) * 0.6, 0.8};
    return std::clamp(int(std::lround(g[a] * lsb + noise(rng))), -2048, 2047);
  }
};

std::vector<unsigned char> record(std::uint8_t type, std::uint32_t ts,
                                  const std::vector<unsigned char>& payload) {
  std::vector<unsigned char> r = {0x1E, type};
  for (int i = 0; i < 4; ++i) r.push_back((ts >> (8 * i)) & 0xFF);
  r.push_back(payload.size() & 0xFF);
  r.push_back((payload.size() >> 8) & 0xFF);
  r.insert(r.end(), payload.begin(), payload.end());
  unsigned char x = 0;
  for (unsigned char c : r) x ^= c;
  r.push_back(static_cast<unsigned char>(~x));
  return r;
}

// A wGT3X-BT-like file: ACTIVITY (12-bit) or ACTIVITY2 (int16) records, log.bin deflated (as
// ActiLife writes it) or stored.
const std::string& gt3xFile(bool activity2, bool deflate) {
  static std::string paths[4];
  std::string& path = paths[(activity2 ? 2 : 0) + (deflate ? 1 : 0)];
  if (!path.empty()) return path;
  path = benchDir() + "icocal_bench_" + std::to_string(hours()) + "h" +
         (activity2 ? "_act2" : "_act") + (deflate ? "_deflate" : "_store") + ".gt3x";
  if (FILE* f = std::fopen(path.c_str(), "rb")) {  // made by an earlier run
    std::fclose(f);
    return path;
  }
  const std::uint32_t t0 = 1700000000;
  std::vector<unsigned char> log = record(0x15, t0, {0, 0, 55, 0, 0, 0, 0x40, 0x09});  // 256
  Motion m;
  long i = 0;
  for (long s = 0; s < hours() * 3600; ++s) {
    std::vector<unsigned char> p;
    if (activity2) {
      for (int k = 0; k < kRate; ++k, ++i)
        for (int a = 0; a < 3; ++a) {
          const auto u = static_cast<std::uint16_t>(std::int16_t(m.axis(i, a, 256)));
          p.push_back(u & 0xFF);
          p.push_back(u >> 8);
        }
    } else {
      std::uint64_t acc = 0;
      int bits = 0;
      for (int k = 0; k < kRate; ++k, ++i)
        for (int a : {1, 0, 2}) {  // Y, X, Z
          acc = (acc << 12) | (unsigned(m.axis(i, a, 256)) & 0xFFF);
          bits += 12;
          while (bits >= 8) {
            p.push_back((acc >> (bits - 8)) & 0xFF);
            bits -= 8;
          }
        }
      if (bits > 0) p.push_back((acc << (8 - bits)) & 0xFF);
    }
    auto r = record(activity2 ? 0x1A : 0x00, t0 + std::uint32_t(s), p);
    log.insert(log.end(), r.begin(), r.end());
  }
  const std::string info = "Serial Number: MOS2E00000000\r\nDevice Type: wGT3XBT\r\nSample Rate: " +
                           std::to_string(kRate) + "\r\nTimeZone: 01:00:00\r\n";
  int err = 0;
  zip_t* za = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!za) std::abort();
  zip_source_t* si = zip_source_buffer(za, info.data(), info.size(), 0);
  zip_file_add(za, "info.txt", si, 0);
  zip_source_t* sl = zip_source_buffer(za, log.data(), log.size(), 0);
  const zip_int64_t idx = zip_file_add(za, "log.bin", sl, 0);
  zip_set_file_compression(za, zip_uint64_t(idx), deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
  if (zip_close(za) != 0) std::abort();
  return path;
}

const std::string& geneactivFile() {
  static std::string path;
  if (!path.empty()) return path;
  path = benchDir() + "icocal_bench_" + std::to_string(hours()) + "h.bin";
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
    return path;
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  std::fputs(
      "Device Identity\r\nDevice Unique Serial Code:000001\r\nDevice Type:GENEActiv\r\n"
      "Device Model:1.1\r\n\r\nDevice Capabilities\r\nAccelerometer Range:-8 to 8\r\n\r\n"
      "Configuration Info\r\nMeasurement Frequency:100 Hz\r\nTime Zone:GMT +01:00\r\n\r\n"
      "Calibration Data\r\nx gain:25600\r\nx offset:0\r\ny gain:25600\r\ny offset:0\r\n"
      "z gain:25600\r\nz offset:0\r\nVolts:300\r\nLux:800\r\n\r\nMemory Status\r\n"
      "Number of Pages:0\r\n\r\n",
      f);
  Motion m;
  const long pages = hours() * 3600 * kRate / 300;
  long i = 0;
  for (long p = 0; p < pages; ++p) {
    const long s = p * 3;  // 300 samples at 100 Hz: 3 s a page
    std::fprintf(f,
                 "Recorded Data\r\nDevice Unique Serial Code:000001\r\nSequence Number:%ld\r\n"
                 "Page Time:2020-01-%02ld %02ld:%02ld:%02ld:000\r\nUnassigned:\r\n"
                 "Temperature:25.0\r\nBattery voltage:4.0\r\nDevice Status:Recording\r\n"
                 "Measurement Frequency:100.0\r\n",
                 p, 1 + s / 86400, s / 3600 % 24, s / 60 % 60, s % 60);
    for (int k = 0; k < 300; ++k, ++i) {
      std::uint64_t w = 0;
      for (int a = 0; a < 3; ++a) w = (w << 12) | (unsigned(m.axis(i, a, 256)) & 0xFFF);
      std::fprintf(f, "%012llX", static_cast<unsigned long long>(w << 12));
    }
    std::fputs("\r\n", f);
  }
  std::fclose(f);
  return path;
}

template <class Reader>
void drain(benchmark::State& state, const std::string& path) {
  std::uint64_t samples = 0, bytes = 0;
  std::vector<Sample> block;
  for (auto _ : state) {
    auto r = Reader::open(path);
    if (!r.ok()) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    double sum = 0;
    while ((*r)->readBlock(block)) sum += block.back().axes[2];
    benchmark::DoNotOptimize(sum);
    samples += (*r)->counts().samples;
    bytes += (*r)->counts().bytes_read;
  }
  state.counters["samples/s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.counters["MB/s"] =
      benchmark::Counter(double(bytes) / 1e6, benchmark::Counter::kIsRate);  // of log.bin / .bin
}

void BM_Gt3xActivity(benchmark::State& state) {
  drain<Gt3xReader>(state, gt3xFile(false, state.range(0) != 0));
}
BENCHMARK(BM_Gt3xActivity)->Arg(0)->Arg(1)->ArgName("deflate")->Unit(benchmark::kMillisecond);

void BM_Gt3xActivity2(benchmark::State& state) {
  drain<Gt3xReader>(state, gt3xFile(true, state.range(0) != 0));
}
BENCHMARK(BM_Gt3xActivity2)->Arg(0)->Arg(1)->ArgName("deflate")->Unit(benchmark::kMillisecond);

void BM_GeneActiv(benchmark::State& state) {
  drain<GeneActivReader>(state, geneactivFile());
}
BENCHMARK(BM_GeneActiv)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace icocal

BENCHMARK_MAIN();
