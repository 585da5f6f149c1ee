// Device layer speed: parsing reports/lines and queueing samples (target ≥ 10 M samples/s per
// source), and the end-to-end latency from a report arriving to the sample being readable by
// the session, as a distribution. Figures: docs/devices.md.
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "device/line_parser.hpp"
#include "device/profile.hpp"
#include "device/reference_protocol.hpp"
#include "device/report_parser.hpp"
#include "device/ring_buffer.hpp"
#include "device/source.hpp"

namespace icocal {
namespace {

using Clock = std::chrono::steady_clock;

DeviceProfile referenceProfile() {
  auto p = loadProfile(std::string(ICOCAL_BENCH_PROFILE_DIR) + "/icocal-mu-imu-hid.json");
  if (!p) std::abort();
  return p.value();
}

std::vector<std::array<std::uint8_t, 64>> referenceReports(int count) {
  std::vector<std::array<std::uint8_t, 64>> reports;
  std::vector<reference::Frame> frames(9);
  for (int r = 0; r < count; ++r) {
    for (int k = 0; k < 9; ++k) {
      frames[static_cast<std::size_t>(k)] = {static_cast<std::int16_t>(r + k),
                                             static_cast<std::int16_t>(-k), 256};
    }
    reports.push_back(reference::encodeReport(static_cast<std::uint16_t>(9 * r), frames, 2100));
  }
  return reports;
}

// Parse full reference reports (9 frames each) and push every sample into the ring; the same
// thread drains the ring in batches, as a reader would.
void BM_ReportParseAndQueue(benchmark::State& state) {
  const DeviceProfile profile = referenceProfile();
  ReportParser parser(profile.report, 3200.0, profile.inputUnits());
  const auto reports = referenceReports(1024);
  SampleRing ring(1 << 16);
  std::vector<Sample> frames(parser.maxFrames()), drained(4096);
  std::size_t i = 0;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    const ReportOutcome r = parser.parse(reports[i++ & 1023], 0.0, frames.data());
    for (std::size_t k = 0; k < r.frames; ++k) ring.push(frames[k]);
    samples += r.frames;
    if (ring.size() >= 4096) benchmark::DoNotOptimize(ring.pop(drained));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["dropped_full"] = static_cast<double>(ring.droppedFull());
}
BENCHMARK(BM_ReportParseAndQueue);

// The same with the consumer on another thread (the real arrangement: reader thread → session).
void BM_ReportParseAndQueueTwoThreads(benchmark::State& state) {
  const DeviceProfile profile = referenceProfile();
  ReportParser parser(profile.report, 3200.0, profile.inputUnits());
  const auto reports = referenceReports(1024);
  SampleRing ring(1 << 16);
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> consumed{0};
  std::thread consumer([&] {
    std::vector<Sample> drained(4096);
    while (!done.load(std::memory_order_relaxed)) {
      const std::size_t n = ring.pop(drained);
      consumed.fetch_add(n, std::memory_order_relaxed);
      if (n == 0) std::this_thread::yield();
    }
  });
  std::vector<Sample> frames(parser.maxFrames());
  std::size_t i = 0;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    const ReportOutcome r = parser.parse(reports[i++ & 1023], 0.0, frames.data());
    for (std::size_t k = 0; k < r.frames; ++k) ring.push(frames[k]);
    samples += r.frames;
  }
  done = true;
  consumer.join();
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["dropped_full_pct"] =
      100.0 * static_cast<double>(ring.droppedFull()) / static_cast<double>(samples);
}
BENCHMARK(BM_ReportParseAndQueueTwoThreads)->UseRealTime();

// MotionCal `Raw:` lines: split a received chunk into lines, parse, queue.
// Lines split from 64-line chunks, parsed, and queued, as the serial reader thread does.
void parseAndQueueLines(benchmark::State& state, const std::string& chunk) {
  LineSplitter split;
  SampleRing ring(1 << 16);
  std::vector<Sample> drained(4096);
  std::string_view line;
  bool overlong = false;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    split.feed(chunk);
    while (split.next(line, overlong)) {
      const LineOutcome o = parseLine(line, LineFormat::Auto);
      if (o.kind == LineKind::Sample) {
        ring.push(o.sample);
        ++samples;
      }
    }
    if (ring.size() >= 4096) benchmark::DoNotOptimize(ring.pop(drained));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * chunk.size()));
}

// MotionCal's `Raw:ax,ay,az,gx,gy,gz,mx,my,mz` (integers).
void BM_SerialRawLinesParseAndQueue(benchmark::State& state) {
  std::string chunk;
  for (int i = 0; i < 64; ++i) {
    chunk += "Raw:" + std::to_string(-120 + i) + ",8000," + std::to_string(310 - i) +
             ",1,2,3,-400,500,600\r\n";
  }
  parseAndQueueLines(state, chunk);
}
BENCHMARK(BM_SerialRawLinesParseAndQueue);

// Plain `t,x,y,z` lines in g with a millisecond time stamp (decimal fractions).
void BM_SerialTxyzLinesParseAndQueue(benchmark::State& state) {
  std::string chunk;
  char line[64];
  for (int i = 0; i < 64; ++i) {
    std::snprintf(line, sizeof line, "%d,%.4f,%.4f,%.4f\n", 1000 + 10 * i, 0.0123 + i * 1e-4,
                  -0.0456, 0.9987 - i * 1e-4);
    chunk += line;
  }
  parseAndQueueLines(state, chunk);
}
BENCHMARK(BM_SerialTxyzLinesParseAndQueue);

void percentiles(benchmark::State& state, std::vector<double>& us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  auto at = [&](double q) {
    return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))];
  };
  state.counters["p50_us"] = at(0.50);
  state.counters["p90_us"] = at(0.90);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = us.back();
  state.counters["n"] = static_cast<double>(us.size());
}

// End to end: a line written to a pty's master arrives at the serial source's reader thread,
// is parsed and queued, and is seen by a consumer polling read() (latency per sample).
void BM_SerialEndToEndLatency(benchmark::State& state) {
  int master = -1, slave = -1;
  char name[256] = {};
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    state.SkipWithError("openpty failed");
    return;
  }
  termios raw{};
  ::tcgetattr(slave, &raw);
  ::cfmakeraw(&raw);
  ::tcsetattr(slave, TCSANOW, &raw);
  SourceOptions options;
  options.profile = "motioncal-raw-serial";
  options.profile_dir = ICOCAL_BENCH_PROFILE_DIR;
  auto source = openSource(std::string("serial:") + name, options);
  if (!source || !(*source)->start()) {
    state.SkipWithError("cannot open the pty as a serial source");
    return;
  }
  ::close(slave);
  constexpr int kLines = 500;
  std::vector<double> latencies_us;
  std::vector<Clock::time_point> sent(kLines);
  std::vector<Sample> buffer(64);
  for (auto _ : state) {
    int seen = 0;
    for (int i = 0; i < kLines; ++i) {
      const std::string line = "Raw:" + std::to_string(i) + ",0,8192,0,0,0,0,0,0\n";
      sent[static_cast<std::size_t>(i)] = Clock::now();
      if (::write(master, line.data(), line.size()) < 0) break;
      // Poll like a session worker would, until this sample is visible (or 100 ms pass).
      const auto deadline = Clock::now() + std::chrono::milliseconds(100);
      while (seen <= i && Clock::now() < deadline) {
        const std::size_t n = (*source)->read(buffer);
        const auto now = Clock::now();
        for (std::size_t k = 0; k < n; ++k) {
          const auto index = static_cast<std::size_t>(buffer[k].axes[0]);
          latencies_us.push_back(
              std::chrono::duration<double, std::micro>(now - sent[index]).count());
          ++seen;
        }
      }
    }
  }
  (*source)->stop();
  ::close(master);
  percentiles(state, latencies_us);
}
BENCHMARK(BM_SerialEndToEndLatency)->Iterations(4)->UseRealTime()->Unit(benchmark::kMillisecond);

// Ring only: the producer pushes a timestamped sample every 100 µs; the consumer spins on pop().
void BM_RingHandoffLatency(benchmark::State& state) {
  SampleRing ring(1024);
  std::vector<double> latencies_us;
  for (auto _ : state) {
    std::atomic<bool> done{false};
    std::thread producer([&] {
      for (int i = 0; i < 2000; ++i) {
        Sample s;
        s.t = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
        ring.push(s);
        const auto until = Clock::now() + std::chrono::microseconds(100);
        while (Clock::now() < until) {
        }
      }
      done = true;
    });
    Sample out[16];
    while (!done.load() || ring.size() > 0) {
      const std::size_t n = ring.pop(out);
      const double now = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
      for (std::size_t k = 0; k < n; ++k) latencies_us.push_back((now - out[k].t) * 1e6);
    }
    producer.join();
  }
  percentiles(state, latencies_us);
}
BENCHMARK(BM_RingHandoffLatency)->Iterations(3)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace icocal

BENCHMARK_MAIN();
