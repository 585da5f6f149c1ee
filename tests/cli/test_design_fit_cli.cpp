// `icocal design` and `icocal fit` as processes: output contracts and refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "core/model/design.hpp"
#include "core/model/fit.hpp"
#include "tests/support/cli_test.hpp"

namespace icocal {
namespace {

namespace fs = std::filesystem;

using test_support::CliTest;
using test_support::ProcessResult;

class Cli : public CliTest {
 protected:
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
};

/// The sensor posesCsv simulates.
Calibration posesTruth() {
  Calibration c;
  c.S << 1.04, 0.008, -0.006, 0.008, 0.97, 0.009, -0.006, 0.009, 1.02;
  c.O << 0.12, -0.09, 0.21;
  return c;
}

Mat3 jsonMat3(const nlohmann::json& j) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      m(r, c) = j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  return m;
}

Vec3 jsonVec3(const nlohmann::json& j) {
  return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

/// Poses of a sensor with known S and O, as counts (units per g = scale), with noise.
std::string posesCsv(std::span<const Vec3> directions, double scale, double sigma, unsigned seed) {
  const Mat3 s = posesTruth().S;
  const Vec3 o = posesTruth().O;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, sigma);
  std::ostringstream csv;
  csv.precision(17);
  csv << "x,y,z,label\n";
  for (const Vec3& a : directions) {
    const Vec3 v = (s.inverse() * a - o + Vec3(n(rng), n(rng), n(rng))) * scale;
    csv << v(0) << "," << v(1) << "," << v(2) << ",pose\n";
  }
  return csv.str();
}

TEST_F(Cli, DesignJsonHasTheContractKeysAndTheorem1) {
  const ProcessResult r = icocal("design --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["targets"].size(), 12u);
  ASSERT_EQ(j["tilt_deg"].size(), 12u);
  ASSERT_EQ(j["moment_inverse"].size(), 9u);
  EXPECT_NEAR(j["moment_inverse"][6][6].get<double>(), 15.0, 1e-9);
  EXPECT_NEAR(j["max_prediction_variance"].get<double>(), 9.0, 1e-9);
  EXPECT_NEAR(j["g_efficiency"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(j["d_efficiency"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["det_moment"].get<double>(), 6.50307e-8, 1e-12);
}

TEST_F(Cli, FitJsonRecoversTheSensorFromCounts) {
  const auto& t = icosahedronTargets();
  const fs::path csv = write("poses.csv", posesCsv(t, 256.0, 0.0005, 1));
  const auto crlb = cramerRaoBound(posesTruth(), t, 0.0005);
  ASSERT_TRUE(crlb.ok());
  for (const char* method : {"geometric", "closed", "recursive"}) {
    const ProcessResult r =
        icocal("fit --input " + csv.string() + " --scale 256 --json --method " + method);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* key :
         {"S", "O", "stderr", "d_efficiency", "g_efficiency", "mse_before_g2", "mse_after_g2",
          "error_before_mg", "error_after_mg", "method", "iterations", "observations"})
      EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j["method"], method);
    EXPECT_EQ(j["observations"], 12);
    EXPECT_EQ(j["stderr"].size(), 9u);
    // Each of the nine within 4 of its Cramér–Rao standard deviations at the 0.5 mg of noise
    // in the file (0.2–0.5 · 10⁻³: the old ±0.005 was 10–25 of them, and passed a fit that
    // ignored --scale's rounding or swapped Sxy and Syz).
    const Params got = Calibration{jsonMat3(j["S"]), jsonVec3(j["O"])}.toParams();
    const Params want = posesTruth().toParams();
    for (int k = 0; k < kParameterCount; ++k)
      EXPECT_NEAR(got(k), want(k), 4 * std::sqrt((*crlb)(k, k)))
          << method << " " << kParameterNames[k];
    EXPECT_LT(j["mse_after_g2"].get<double>(), j["mse_before_g2"].get<double>() / 100);
    EXPECT_GT(j["d_efficiency"].get<double>(), 0.99);
  }
}

TEST_F(Cli, FitTextShowsUnitsAndUncertainty) {
  const fs::path csv = write("poses.csv", posesCsv(icosahedronTargets(), 1.0, 0.001, 2));
  const ProcessResult r = icocal("fit -i " + csv.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Ox  ="), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" mg"), std::string::npos);
  EXPECT_NE(r.out.find("±"), std::string::npos);
  EXPECT_NE(r.out.find("D-efficiency"), std::string::npos);
}

TEST_F(Cli, SixAxisPosesFitOffsetsAndScalesOrAreRefusedForTheFullModel) {
  const std::vector<Vec3> six = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                 -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  std::vector<Vec3> twelve(six);
  twelve.insert(twelve.end(), six.begin(), six.end());
  const fs::path csv = write("six.csv", posesCsv(twelve, 1.0, 0.001, 3));
  // By default the cross-axis terms the poses cannot determine are held at 0, and said so.
  ProcessResult r = icocal("fit --input " + csv.string() + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["model"], "offset-scale-6");
  EXPECT_EQ(j["held"], nlohmann::json::array({"Sxy", "Sxz", "Syz"}));
  EXPECT_FALSE(j["verdict"]["good_enough"]);
  EXPECT_NE(j["verdict"]["reasons"].dump().find("tilted"), std::string::npos) << r.out;
  // The full model, asked for explicitly, is refused on stderr naming a cross-axis term.
  r = icocal("fit --input " + csv.string() + " --json --model symmetric-9");
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("Sxy"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tilted"), std::string::npos) << r.err;
}

TEST_F(Cli, TenPosesWithOneOffSayTheTestCannotTellWhich) {
  // Ten poses for nine parameters, the third 80 mg long: one residual degree of freedom, so
  // the verdict says a pose is off without naming one (in text and JSON).
  std::vector<Vec3> ten(icosahedronTargets().begin(), icosahedronTargets().begin() + 10);
  ten[2] *= 1.08;
  const fs::path csv = write("ten.csv", posesCsv(ten, 1.0, 0.001, 5));
  ProcessResult r = icocal("fit --input " + csv.string() + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["verdict"]["good_enough"]);
  EXPECT_TRUE(j["verdict"]["outliers"].empty()) << j["verdict"].dump(1);
  // Every pose the others predict at all (8 here: two have leverage 1), the third among them.
  const auto& undecided = j["verdict"]["undecided_outliers"];
  EXPECT_GE(undecided.size(), 2u) << j["verdict"].dump(1);
  EXPECT_NE(std::find(undecided.begin(), undecided.end(), 3), undecided.end()) << undecided;
  EXPECT_NE(j["verdict"]["reasons"].dump().find("10 poses cannot tell which"), std::string::npos)
      << j["verdict"].dump(1);
  r = icocal("fit --input " + csv.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("The poses disagree: one of pose 1, pose 2,"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("outlier:"), std::string::npos) << r.out;
}

TEST_F(Cli, NanRowsAreReportedWithTheirLineAndCounted) {
  std::string text = posesCsv(icosahedronTargets(), 1.0, 0.001, 4);
  text += "nan,0,1,bad\n";
  const fs::path csv = write("nan.csv", text);
  const ProcessResult r = icocal("fit --input " + csv.string() + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find(":14"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["rejected"], 1);
}

TEST_F(Cli, MissingFileAndBadOptionsAreRefused) {
  ProcessResult r = icocal("fit --input " + (dir_ / "absent.csv").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("absent.csv"), std::string::npos) << r.err;
  const fs::path csv = write("poses.csv", posesCsv(icosahedronTargets(), 1.0, 0.001, 5));
  r = icocal("fit --input " + csv.string() + " --method magic");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("magic"), std::string::npos) << r.err;
  r = icocal("fit --input " + csv.string() + " --scale -3");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--scale"), std::string::npos) << r.err;
}

// `icocal demo` with the simulator's imperfections: a per-pose model error well above the 2 mg
// the session assumes shows in the scatter (χ²/dof), so the standard errors grow; the runs are
// seeded (the same output twice).
TEST_F(Cli, DemoWithAPoseErrorAndCorrelatedNoiseReportsLargerStandardErrors) {
  const auto oxStderr = [](const std::string& out) -> double {
    const std::size_t at = out.find("  Ox ");
    EXPECT_NE(at, std::string::npos) << out;
    if (at == std::string::npos) return NAN;
    const std::size_t pm = out.find("± ", at);
    return std::stod(out.substr(pm + std::string("± ").size(), 12));
  };
  const ProcessResult ideal = icocal("demo --seed 3");
  const std::string args = "demo --seed 3 --pose-error 10 --noise-correlation 0.1";
  const ProcessResult rough = icocal(args);
  ASSERT_TRUE(ideal.status == 0 || ideal.status == 1) << ideal.err;
  ASSERT_TRUE(rough.status == 0 || rough.status == 1) << rough.err;
  EXPECT_NE(rough.out.find("Verdict: "), std::string::npos) << rough.out;
  EXPECT_GT(oxStderr(rough.out), 2.0 * oxStderr(ideal.out)) << ideal.out << rough.out;
  EXPECT_EQ(icocal(args).out, rough.out);
  EXPECT_EQ(icocal("demo --pose-error -1").status, 2);
  EXPECT_EQ(icocal("demo --noise-correlation 20").status, 2);
}

}  // namespace
}  // namespace icocal
