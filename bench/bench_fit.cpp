// Fit time per method and observation count, and the accuracy of each estimator against the
// Cramér–Rao bound (printed as a table after the timings). Figures: docs/core.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>

#include "core/model/fit.hpp"

namespace icocal {
namespace {

Calibration adxlTruth() {
  Calibration c;
  c.S << 1.04, 0.008, -0.006, 0.008, 0.97, 0.009, -0.006, 0.009, 1.02;
  c.O << 0.12, -0.09, 0.21;
  return c;
}

Vec3 randomDirection(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

/// Noisy observations at the given directions (the icosahedron repeated for large counts).
std::vector<Observation> noisyPoses(std::span<const Vec3> directions, std::size_t count,
                                    double sigma, std::mt19937_64& rng) {
  const Calibration truth = adxlTruth();
  const Mat3 s_inv = truth.S.inverse();
  std::normal_distribution<double> noise(0, sigma);
  std::vector<Observation> obs(count);
  for (std::size_t i = 0; i < count; ++i) {
    obs[i].mean = s_inv * directions[i % directions.size()] - truth.O +
                  Vec3(noise(rng), noise(rng), noise(rng));
    obs[i].covariance = Mat3::Identity() * sigma * sigma;
  }
  return obs;
}

std::vector<Vec3> icosahedron() {
  return {icosahedronTargets().begin(), icosahedronTargets().end()};
}

void BM_Estimate(benchmark::State& state, FitMethod method) {
  std::mt19937_64 rng(1);
  const auto obs = noisyPoses(icosahedron(), static_cast<std::size_t>(state.range(0)), 0.004, rng);
  FitOptions options;
  options.method = method;
  for (auto _ : state) {
    auto e = estimateCalibration(obs, options);
    if (!e) state.SkipWithError(e.error().message.c_str());
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_FullFit(benchmark::State& state) {
  // Estimate plus covariance, residuals and the posterior design metrics (max d search).
  std::mt19937_64 rng(1);
  const auto obs = noisyPoses(icosahedron(), static_cast<std::size_t>(state.range(0)), 0.004, rng);
  for (auto _ : state) {
    auto f = fitCalibration(obs);
    benchmark::DoNotOptimize(f);
  }
}

BENCHMARK_CAPTURE(BM_Estimate, closed, FitMethod::kClosedForm)
    ->Arg(12)
    ->Arg(1000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Estimate, recursive, FitMethod::kRecursive)
    ->Arg(12)
    ->Arg(1000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Estimate, geometric, FitMethod::kGeometric)
    ->Arg(12)
    ->Arg(1000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FullFit)->Arg(12)->Arg(1000)->Unit(benchmark::kMicrosecond);

/// RMSE / sqrt(CRLB) per parameter over seeded Monte-Carlo trials.
void accuracyTable() {
  struct Design {
    const char* name;
    std::vector<Vec3> directions;
  };
  std::mt19937_64 rng(2015);
  std::vector<Vec3> random12, ico24 = icosahedron();
  for (int i = 0; i < 12; ++i) random12.push_back(randomDirection(rng));
  const Mat3 turn = Eigen::AngleAxisd(0.5, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  for (const Vec3& t : icosahedronTargets()) ico24.push_back(turn * t);
  const std::vector<Design> designs = {
      {"icosahedron (12)", icosahedron()},
      {"12 random poses", random12},
      {"24 poses (2 icosahedra)", ico24},
  };
  const double sigma = 0.001;
  const int trials = 2000;
  std::printf("\nRMSE / sqrt(CRLB), sigma = 1 mg per axis, %d trials\n", trials);
  std::printf("%-26s %-10s", "design", "method");
  for (const char* n : kParameterNames) std::printf(" %6s", n);
  std::printf("  D-eff\n");
  for (const Design& d : designs) {
    const Calibration truth = adxlTruth();
    const auto clean = noisyPoses(d.directions, d.directions.size(), 0.0, rng);
    std::vector<Observation> stated = clean;
    for (Observation& o : stated) o.covariance = Mat3::Identity() * sigma * sigma;
    auto crlb = parameterCovariance(truth, stated, sigma);
    if (!crlb) {
      std::printf("%-26s CRLB: %s\n", d.name, crlb.error().message.c_str());
      continue;
    }
    std::vector<Vec3> dirs = d.directions;
    const double deff = evaluateDesign(dirs).d_efficiency;
    std::printf("%-26s %-10s", d.name, "sqrtCRLB");
    for (int k = 0; k < 9; ++k) std::printf(" %6.3f", 1000 * std::sqrt((*crlb)(k, k)));
    std::printf("  (x 1e-3)\n");
    for (FitMethod m : {FitMethod::kGeometric, FitMethod::kClosedForm, FitMethod::kRecursive}) {
      FitOptions options;
      options.method = m;
      Params sq = Params::Zero();
      int ok = 0;
      std::mt19937_64 trial_rng(7);
      std::normal_distribution<double> noise(0, sigma);
      for (int t = 0; t < trials; ++t) {
        std::vector<Observation> obs = stated;
        for (Observation& o : obs)
          o.mean += Vec3(noise(trial_rng), noise(trial_rng), noise(trial_rng));
        auto e = estimateCalibration(obs, options);
        if (!e) continue;
        sq += (e->calibration.toParams() - truth.toParams()).cwiseAbs2();
        ++ok;
      }
      const Params ratio = (sq / ok).cwiseSqrt().cwiseQuotient(crlb->diagonal().cwiseSqrt());
      std::printf("%-26s %-10s", d.name, std::string(toString(m)).c_str());
      for (int k = 0; k < 9; ++k) std::printf(" %6.3f", ratio(k));
      std::printf("  %.3f\n", deff);
    }
  }
}

}  // namespace
}  // namespace icocal

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  icocal::accuracyTable();
  return 0;
}
