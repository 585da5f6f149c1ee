// Speed of the capture pipeline: stillness detection, target matching and session updates per
// sample, the snapshot the GUI copies each frame, and `icocal calibrate`'s work on a 3 MB
// recording (parsing alone, then parsing + still windows + fit). Figures: docs/capture.md.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"
#include "core/capture/stillness.hpp"
#include "core/files/recording.hpp"
#include "core/model/fit.hpp"

namespace icocal {
namespace {

// A 12-target tour at the ADXL345's top output rate, 3200 Hz: 2 s moves, 3 s holds, with the
// part's noise at that rate (22.6 mg rms per axis, SimulatedSensor::noiseAtRate).
const std::vector<Sample>& tourAt3200Hz() {
  static const std::vector<Sample> samples = [] {
    TourOptions options;
    options.rate_hz = 3200.0;
    options.seed = 5;
    SimulatedTour tour(SimulatedSensor::adxl345(5, 3200.0), options);
    std::vector<Sample> out;
    Sample s;
    while (tour.next(s)) out.push_back(s);
    return out;
  }();
  return samples;
}

SensorIdentity adxl345Identity() {
  SensorIdentity id;
  const SimulatedSensor sensor = SimulatedSensor::adxl345(5, 3200.0);
  id.input = sensor.units;
  id.rate_hz = 3200.0;
  id.noise_g = sensor.noise_g;
  return id;
}

// The session options for that sensor: the stillness threshold follows its noise.
SessionOptions adxl345Options() {
  SessionOptions o;
  o.stillness = stillnessFor(adxl345Identity().noise_g, 3200.0);
  return o;
}

// Stillness detector alone.
void BM_Stillness(benchmark::State& state) {
  const auto& samples = tourAt3200Hz();
  const InputUnits units = adxl345Identity().input;
  for (auto _ : state) {
    StillnessDetector d(adxl345Options().stillness, units);
    for (const Sample& s : samples) benchmark::DoNotOptimize(d.push(s));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(samples.size()));
}
BENCHMARK(BM_Stillness)->Unit(benchmark::kMillisecond);

// The whole pipeline: a fresh auto-capture session fed the tour — stillness, target matching
// at each hold, the 12 captures with their refits (geometric fit, leave-one-out, verdict).
void BM_SessionTour(benchmark::State& state) {
  const auto& samples = tourAt3200Hz();
  const SensorIdentity id = adxl345Identity();
  int captures = 0;
  for (auto _ : state) {
    Session session(id, adxl345Options());
    captures = session.feed(samples);
    benchmark::DoNotOptimize(session.snapshot().residual_rms_mg);
  }
  if (captures != 12) state.SkipWithError("the tour did not capture 12 poses");
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(samples.size()));
}
BENCHMARK(BM_SessionTour)->Unit(benchmark::kMillisecond);

// The steady per-sample cost once poses exist: a session holding 12 poses (with its fit)
// fed the tour again, every target already captured (so matching runs at each hold but
// nothing is refitted).
void BM_SessionSteady(benchmark::State& state) {
  const auto& samples = tourAt3200Hz();
  Session session(adxl345Identity(), adxl345Options());
  if (session.feed(samples) != 12) state.SkipWithError("the tour did not capture 12 poses");
  double t0 = samples.back().t + 10.0;
  std::vector<Sample> shifted = samples;
  for (auto _ : state) {
    state.PauseTiming();
    for (std::size_t k = 0; k < shifted.size(); ++k) shifted[k].t = samples[k].t + t0;
    t0 += samples.back().t + 10.0;
    state.ResumeTiming();
    benchmark::DoNotOptimize(session.feed(shifted));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(samples.size()));
}
BENCHMARK(BM_SessionSteady)->Unit(benchmark::kMillisecond);

// One refit after a capture: 12 poses, geometric fit, leave-one-out, verdict.
void BM_SessionRecompute(benchmark::State& state) {
  Session session(adxl345Identity(), adxl345Options());
  session.feed(tourAt3200Hz());
  const Observation last = session.observations().back();
  for (auto _ : state) {
    (void)session.undo();
    benchmark::DoNotOptimize(session.addObservation(last));
  }
  state.SetLabel("undo + add = 2 refits per iteration");
}
BENCHMARK(BM_SessionRecompute)->Unit(benchmark::kMicrosecond);

// What the GUI does each frame: refresh the live fields and copy the snapshot.
void BM_SnapshotCopy(benchmark::State& state) {
  Session session(adxl345Identity(), adxl345Options());
  session.feed(tourAt3200Hz());
  for (auto _ : state) {
    SessionSnapshot copy = session.snapshot();
    benchmark::DoNotOptimize(copy.poses.data());
  }
}
BENCHMARK(BM_SnapshotCopy)->Unit(benchmark::kMicrosecond);

// A 3 MB recording `t,x,y,z` of a 16-bit ADC centred on 32768 (16384 counts/g) at 100 Hz:
// 12 holds of 98 s with 2 s moves, 120 000 rows.
const std::string& recording3MB() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() /
                           ("icocal-bench-" + std::to_string(::getpid()) + ".csv"))
                              .string();
    auto sensor = SimulatedSensor::adxl345(6);
    sensor.units.zero = Vec3::Constant(32768.0);
    sensor.units.sensitivity = 16384.0;
    TourOptions options;
    options.hold_s = 98.0;
    options.seed = 6;
    SimulatedTour tour(sensor, options);
    std::ofstream out(p);
    out << "t,x,y,z\n";
    Sample s;
    char line[96];
    while (tour.next(s)) {
      std::snprintf(line, sizeof line, "%.2f,%.0f,%.0f,%.0f\n", s.t, s.axes[0], s.axes[1],
                    s.axes[2]);
      out << line;
    }
    return p;
  }();
  return path;
}

InputUnits recordingUnits() {
  InputUnits u;
  u.zero = Vec3::Constant(32768.0);
  u.sensitivity = 16384.0;
  return u;
}

// Parsing alone (RecordingReader).
void BM_ParseRecording(benchmark::State& state) {
  const std::string& path = recording3MB();
  std::size_t rows = 0;
  for (auto _ : state) {
    auto reader = RecordingReader::open(path);
    Sample s;
    rows = 0;
    while (reader->next(s)) ++rows;
    benchmark::DoNotOptimize(rows);
  }
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(std::filesystem::file_size(path)));
  state.SetLabel(std::to_string(rows) + " rows, " +
                 std::to_string(std::filesystem::file_size(path)) + " bytes");
}
BENCHMARK(BM_ParseRecording)->Unit(benchmark::kMillisecond);

// What `icocal calibrate` does: parse, still windows, geometric fit.
void BM_CalibrateRecording(benchmark::State& state) {
  const std::string& path = recording3MB();
  std::size_t windows = 0;
  for (auto _ : state) {
    auto reader = RecordingReader::open(path);
    const StillWindows found = findStillWindows([&](Sample& s) { return reader->next(s); },
                                                StillnessOptions{}, recordingUnits());
    windows = found.windows.size();
    auto fit = fitCalibration(found.windows);
    benchmark::DoNotOptimize(fit.ok());
  }
  if (windows != 12) state.SkipWithError("expected 12 still windows");
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(std::filesystem::file_size(path)));
}
BENCHMARK(BM_CalibrateRecording)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace icocal

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove(icocal::recording3MB());
  return 0;
}
