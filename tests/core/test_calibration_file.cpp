// The calibration file: bit-exact round trip of a real fit, the golden file, and every refusal
// of the strict reader (each key missing, each value mistyped, NaN, asymmetric S, ...).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include <Eigen/LU>

#include "core/files/calibration_file.hpp"
#include "core/model/design.hpp"
#include "core/model/fit.hpp"

#ifndef ICOCAL_TEST_DATA_DIR
#error "ICOCAL_TEST_DATA_DIR must name tests/data"
#endif

namespace icocal {
namespace {

using Json = nlohmann::ordered_json;

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Observations of the 12 targets by a sensor with a known calibration, with noise.
std::vector<Observation> simulatedObservations(std::uint64_t seed) {
  Calibration truth;
  truth.S << 1.02, 0.004, -0.003, 0.004, 0.985, 0.002, -0.003, 0.002, 1.01;
  truth.O << 0.031, -0.052, 0.12;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.0004);
  std::vector<Observation> obs;
  const Mat3 s_inverse = truth.S.inverse();
  for (int k = 0; k < kTargetCount; ++k) {
    Observation o;
    const Vec3 a = icosahedronTargets()[std::size_t(k)];
    o.mean = s_inverse * a - truth.O + Vec3(noise(rng), noise(rng), noise(rng));
    o.covariance = Mat3::Identity() * 1.6e-7;
    o.covariance(0, 1) = o.covariance(1, 0) = 1e-9 * k;
    o.samples = 100 + std::size_t(k);
    o.t_start = 10.0 * k + 0.1;
    o.t_end = o.t_start + 1.0 + 0.01 * k;
    o.temperature = k % 3 == 0 ? NAN : 21.0 + 0.1 * k;
    o.target = k;
    obs.push_back(o);
  }
  return obs;
}

SensorIdentity testSensor() {
  SensorIdentity id;
  id.name = "ADXL345 wrist \"left\"";
  id.transport = "hid";
  id.vid = 0x0483;
  id.pid = 0x5750;
  id.serial = "SN-000123";
  id.profile = "adxl345-hid";
  id.units = "counts";
  id.input.sensitivity = 256.0;
  id.input.zero = Vec3(0.0, 0.0, 0.0);
  id.input.range_g = 2.0;
  id.rate_hz = 100.0;
  return id;
}

// Every field the file stores, compared to the last bit.
void expectSameRecord(const CalibrationFile& a, const CalibrationFile& b) {
  EXPECT_EQ(a.sensor.name, b.sensor.name);
  EXPECT_EQ(a.sensor.transport, b.sensor.transport);
  EXPECT_EQ(a.sensor.vid, b.sensor.vid);
  EXPECT_EQ(a.sensor.pid, b.sensor.pid);
  EXPECT_EQ(a.sensor.serial, b.sensor.serial);
  EXPECT_EQ(a.sensor.profile, b.sensor.profile);
  EXPECT_EQ(a.sensor.units, b.sensor.units);
  EXPECT_TRUE(sameBits(a.sensor.input.sensitivity, b.sensor.input.sensitivity));
  EXPECT_TRUE(sameBits(a.sensor.input.range_g, b.sensor.input.range_g));
  EXPECT_TRUE(sameBits(a.sensor.rate_hz, b.sensor.rate_hz));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(sameBits(a.sensor.input.zero(i), b.sensor.input.zero(i)));
  EXPECT_EQ(a.created, b.created);
  EXPECT_EQ(a.software_version, b.software_version);
  const FitResult &fa = a.fit, &fb = b.fit;
  for (int i = 0; i < 9; ++i) {
    EXPECT_TRUE(sameBits(fa.calibration.S.data()[i], fb.calibration.S.data()[i])) << i;
    EXPECT_TRUE(sameBits(fa.standard_errors(i), fb.standard_errors(i))) << i;
    for (int j = 0; j < 9; ++j) EXPECT_TRUE(sameBits(fa.covariance(i, j), fb.covariance(i, j)));
  }
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(sameBits(fa.calibration.O(i), fb.calibration.O(i)));
  EXPECT_EQ(fa.method, fb.method);
  EXPECT_EQ(fa.iterations, fb.iterations);
  EXPECT_EQ(fa.observations, fb.observations);
  EXPECT_EQ(fa.rejected, fb.rejected);
  EXPECT_TRUE(sameBits(fa.chi2, fb.chi2));
  EXPECT_EQ(fa.dof, fb.dof);
  EXPECT_TRUE(sameBits(fa.covariance_scale, fb.covariance_scale));
  EXPECT_TRUE(sameBits(fa.design.d_efficiency, fb.design.d_efficiency));
  EXPECT_TRUE(sameBits(fa.design.g_efficiency, fb.design.g_efficiency));
  EXPECT_TRUE(sameBits(fa.mse_before_g2, fb.mse_before_g2));
  EXPECT_TRUE(sameBits(fa.mse_after_g2, fb.mse_after_g2));
  EXPECT_TRUE(sameBits(fa.error_before_mg, fb.error_before_mg));
  EXPECT_TRUE(sameBits(fa.error_after_mg, fb.error_after_mg));
  ASSERT_EQ(fa.residuals_g.size(), fb.residuals_g.size());
  for (std::size_t i = 0; i < fa.residuals_g.size(); ++i)
    EXPECT_TRUE(sameBits(fa.residuals_g[i], fb.residuals_g[i])) << i;
  EXPECT_EQ(fa.warnings, fb.warnings);
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (std::size_t k = 0; k < a.observations.size(); ++k) {
    const Observation &oa = a.observations[k], &ob = b.observations[k];
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(sameBits(oa.mean(i), ob.mean(i))) << k;
    for (int i = 0; i < 9; ++i)
      EXPECT_TRUE(sameBits(oa.covariance.data()[i], ob.covariance.data()[i])) << k;
    EXPECT_EQ(oa.samples, ob.samples);
    EXPECT_TRUE(sameBits(oa.t_start, ob.t_start));
    EXPECT_TRUE(sameBits(oa.t_end, ob.t_end));
    EXPECT_EQ(std::isnan(oa.temperature), std::isnan(ob.temperature)) << k;
    if (!std::isnan(oa.temperature)) {
      EXPECT_TRUE(sameBits(oa.temperature, ob.temperature));
    }
    EXPECT_EQ(oa.target, ob.target);
  }
}

CalibrationFile fittedRecord() {
  auto obs = simulatedObservations(3);
  Observation broken = obs[0];
  broken.mean(1) = NAN;  // rejected by the fit and left out of the file
  obs.push_back(broken);
  auto fit = fitCalibration(obs);
  EXPECT_TRUE(fit.ok()) << fit.error().message;
  auto record = makeCalibrationFile(testSensor(), *fit, obs);
  EXPECT_TRUE(record.ok()) << record.error().message;
  return *record;
}

TEST(CalibrationFile, RoundTripOfARealFitIsBitExact) {
  const CalibrationFile record = fittedRecord();
  EXPECT_EQ(record.observations.size(), 12u);  // the NaN one is not stored
  EXPECT_EQ(record.fit.rejected, 1u);
  const std::string path = testing::TempDir() + "roundtrip.icocal.json";
  ASSERT_TRUE(writeCalibrationFile(path, record).ok());
  auto loaded = readCalibrationFile(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  expectSameRecord(record, *loaded);
  // And writing what was read gives the same bytes.
  EXPECT_EQ(formatCalibrationFile(*loaded), readText(path));
}

TEST(CalibrationFile, ExtremeDoublesRoundTrip) {
  CalibrationFile record = fittedRecord();
  // Values whose shortest decimal form is long or unusual still read back to the same bits.
  record.fit.covariance(0, 0) = 4.9406564584124654e-324;  // the smallest subnormal
  record.fit.covariance(1, 1) = 1.7976931348623157e308;
  record.fit.covariance(2, 3) = 0.1 + 0.2;
  record.fit.covariance(3, 2) = -0.0;
  record.observations[1].t_start = 1.0 / 3.0;
  record.sensor.input.range_g = INFINITY;  // stored as null: no range known
  auto loaded = parseCalibrationFile(formatCalibrationFile(record));
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  expectSameRecord(record, *loaded);
  EXPECT_TRUE(std::signbit(loaded->fit.covariance(3, 2)));
}

// The golden record: literal values, residuals from the model.
CalibrationFile goldenRecord() {
  CalibrationFile f;
  f.sensor = testSensor();
  f.created = "2026-12-13T05:30:00Z";
  f.software_version = "0.1.0";
  FitResult& fit = f.fit;
  fit.calibration.S << 1.0123, 0.0021, -0.0012, 0.0021, 0.9876, 0.0034, -0.0012, 0.0034, 1.0045;
  fit.calibration.O << 0.0312, -0.0153, 0.1204;
  fit.method = FitMethod::kGeometric;
  fit.iterations = 5;
  fit.rejected = 0;
  fit.standard_errors << 1e-4, 5e-5, 5e-5, 1.1e-4, 6e-5, 1.2e-4, 2e-4, 2.1e-4, 2.5e-4;
  fit.covariance = fit.standard_errors.array().square().matrix().asDiagonal();
  fit.covariance(0, 6) = fit.covariance(6, 0) = 1.5e-9;
  fit.design.d_efficiency = 0.9987;
  fit.design.g_efficiency = 0.9912;
  fit.mse_before_g2 = 0.0123;
  fit.mse_after_g2 = 1.6e-7;
  fit.error_before_mg = 98.7;
  fit.error_after_mg = 0.31;
  fit.chi2 = 2.75;
  fit.dof = 3;
  fit.covariance_scale = 1.0;
  fit.warnings = {"pose 7 was held for only 0.8 s"};
  // The local gravity and the sources of the observations (optional on reading). No
  // temperature term: `apply` of this file is compared with S and O alone (test_calibration_cli).
  f.sources = {CalibrationSource{"desk", "session.icocal-journal", 12, 0.0}};
  f.gravity.g_m_s2 = 9.8191;
  f.gravity.source = "WGS-84 normal gravity at latitude 60.0000°, altitude 0 m";
  f.gravity.set = true;
  for (int k = 0; k < kTargetCount; ++k) {
    Observation o;
    o.mean = fit.calibration.S.inverse() * icosahedronTargets()[std::size_t(k)] - fit.calibration.O;
    o.mean = (o.mean * 1e4).array().round().matrix() / 1e4;  // four decimals, like a table
    o.covariance = Mat3::Identity() * 1.6e-7;
    o.samples = 200;
    o.t_start = 12.5 * k;
    o.t_end = 12.5 * k + 2.0;
    o.temperature = k < 6 ? 22.5 : NAN;
    o.target = k;
    f.observations.push_back(o);
    fit.residuals_g.push_back(f.calibratedFromG(o.mean, o.temperature).norm() - 1.0);
  }
  fit.observations = f.observations.size();
  return f;
}

const std::string kGoldenPath = std::string(ICOCAL_TEST_DATA_DIR) + "/golden.icocal.json";

TEST(CalibrationFile, GoldenFileReadsToItsValuesAndRewritesByteForByte) {
  if (std::getenv("ICOCAL_UPDATE_GOLDEN")) {  // regenerate after a deliberate format change
    ASSERT_TRUE(writeCalibrationFile(kGoldenPath, goldenRecord()).ok());
  }
  const std::string golden = readText(kGoldenPath);
  ASSERT_FALSE(golden.empty()) << kGoldenPath;
  auto loaded = readCalibrationFile(kGoldenPath);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  const CalibrationFile& f = *loaded;
  EXPECT_EQ(f.sensor.name, "ADXL345 wrist \"left\"");
  EXPECT_EQ(f.sensor.vid, 0x0483);
  EXPECT_EQ(f.sensor.pid, 0x5750);
  EXPECT_EQ(f.created, "2026-12-13T05:30:00Z");
  EXPECT_EQ(f.fit.calibration.S(0, 0), 1.0123);
  EXPECT_EQ(f.fit.calibration.S(2, 1), 0.0034);
  EXPECT_EQ(f.fit.calibration.O(2), 0.1204);
  EXPECT_EQ(f.fit.standard_errors(8), 2.5e-4);
  EXPECT_EQ(f.fit.covariance(6, 0), 1.5e-9);
  EXPECT_EQ(f.fit.design.d_efficiency, 0.9987);
  EXPECT_EQ(f.fit.error_after_mg, 0.31);
  EXPECT_EQ(f.fit.method, FitMethod::kGeometric);
  EXPECT_EQ(f.fit.model, "symmetric-9");
  EXPECT_EQ(f.fit.held, kFitAll);
  EXPECT_EQ(f.gravity.g_m_s2, 9.8191);
  EXPECT_TRUE(f.gravity.set);
  EXPECT_FALSE(f.gravity.output_in_standard_g);
  EXPECT_FALSE(f.temperature.has_value());
  ASSERT_EQ(f.sources.size(), 1u);
  EXPECT_EQ(f.sources[0].kind, "desk");
  EXPECT_FALSE(f.failed);
  ASSERT_EQ(f.observations.size(), 12u);
  EXPECT_EQ(f.observations[11].target, 11);
  EXPECT_EQ(f.observations[5].temperature, 22.5);
  EXPECT_TRUE(std::isnan(f.observations[6].temperature));
  EXPECT_EQ(f.observations[3].t_end, 39.5);
  // The golden file is what this code writes for the golden record, byte for byte...
  const CalibrationFile expected = goldenRecord();
  expectSameRecord(expected, f);
  EXPECT_EQ(formatCalibrationFile(expected), golden);
  // ...and reading then writing it changes nothing.
  EXPECT_EQ(formatCalibrationFile(f), golden);
}

// --- Refusals -------------------------------------------------------------------------------

Json goldenJson() {
  return Json::parse(readText(kGoldenPath));
}

std::string refusal(const Json& doc) {
  auto r = calibrationFileFromJson(doc, "test.icocal.json");
  return r.ok() ? std::string("(accepted)") : r.error().message;
}

// Calls f(pointer) for every value in the document, depth first.
void forEachValue(const Json& j, const Json::json_pointer& at,
                  const std::function<void(const Json::json_pointer&, const Json&)>& f) {
  f(at, j);
  if (j.is_object())
    for (auto it = j.begin(); it != j.end(); ++it) forEachValue(*it, at / it.key(), f);
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) forEachValue(j[i], at / i, f);
}

// "/observations/3/mean/1" -> "observations[3].mean[1]", the reader's way of naming a field.
std::string fieldName(const Json::json_pointer& p) {
  std::string out;
  std::string s = p.to_string();
  std::size_t i = 1;
  while (i <= s.size()) {
    const std::size_t j = std::min(s.find('/', i), s.size());
    const std::string token = s.substr(i, j - i);
    const bool numeric =
        !token.empty() && token.find_first_not_of("0123456789") == std::string::npos;
    out += numeric ? "[" + token + "]" : (out.empty() ? token : "." + token);
    i = j + 1;
  }
  return out;
}

TEST(CalibrationFile, EveryMissingKeyIsRefusedByName) {
  const Json doc = goldenJson();
  int checked = 0;
  forEachValue(doc, Json::json_pointer(), [&](const Json::json_pointer& at, const Json&) {
    if (at.empty()) return;
    const std::string last = at.back();
    if (!at.parent_pointer().empty() && doc.at(at.parent_pointer()).is_array()) return;
    // Optional top-level keys (TopLevelKeysOfLaterVersionsAreOptional).
    if (at.parent_pointer().empty() &&
        (last == "held" || last == "gravity" || last == "temperature" || last == "sources"))
      return;
    Json broken = doc;
    broken.at(at.parent_pointer()).erase(last);
    const std::string message = refusal(broken);
    EXPECT_NE(message.find("'" + fieldName(at) + "' is missing"), std::string::npos)
        << at.to_string() << ": " << message;
    ++checked;
  });
  EXPECT_GT(checked, 40);
}

TEST(CalibrationFile, TopLevelKeysOfLaterVersionsAreOptional) {
  // A file from before those keys has no held, gravity, temperature or sources: it reads as the
  // full model, gravity not set, no temperature term, no sources.
  Json doc = goldenJson();
  for (const char* key : {"held", "gravity", "temperature", "sources"}) doc.erase(key);
  auto f = calibrationFileFromJson(doc, "old.icocal.json");
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->fit.held, kFitAll);
  EXPECT_FALSE(f->gravity.set);
  EXPECT_EQ(f->gravity.g_m_s2, kStandardGravity);
  EXPECT_FALSE(f->temperature.has_value());
  EXPECT_TRUE(f->sources.empty());
  // A held list that contradicts the model is refused by name.
  Json wrong = goldenJson();
  wrong["held"] = Json::array({"Sxy", "Sxz", "Syz"});
  EXPECT_NE(refusal(wrong).find("'model'"), std::string::npos) << refusal(wrong);
  wrong["model"] = "offset-scale-6";
  EXPECT_EQ(refusal(wrong), "(accepted)");
  wrong["held"] = Json::array({"Sxq"});
  EXPECT_NE(refusal(wrong).find("'held[0]'"), std::string::npos) << refusal(wrong);
  Json far = goldenJson();
  far["gravity"]["m_s2"] = 9.9;
  EXPECT_NE(refusal(far).find("'gravity.m_s2'"), std::string::npos) << refusal(far);
  far = goldenJson();
  far["gravity"]["output"] = "furlongs";
  EXPECT_NE(refusal(far).find("'gravity.output'"), std::string::npos) << refusal(far);
}

TEST(CalibrationFile, EveryMistypedValueIsRefusedByName) {
  const Json doc = goldenJson();
  int checked = 0;
  forEachValue(doc, Json::json_pointer(), [&](const Json::json_pointer& at, const Json& v) {
    if (at.empty() || v.is_object() || v.is_array()) return;
    if (at.to_string().rfind("/fit/warnings", 0) == 0) {  // strings in a list of strings
      Json broken = doc;
      broken[at] = 7;
      EXPECT_NE(refusal(broken).find(fieldName(at)), std::string::npos);
      return;
    }
    Json broken = doc;
    broken[at] = v.is_string() ? Json(42) : Json("42");
    const std::string message = refusal(broken);
    EXPECT_NE(message.find("'" + fieldName(at) + "'"), std::string::npos)
        << at.to_string() << ": " << message;
    EXPECT_NE(message.find("expected"), std::string::npos) << message;
    ++checked;
  });
  EXPECT_GT(checked, 300);
  // Containers replaced by scalars, and arrays of the wrong length.
  for (const char* p : {"/sensor", "/S", "/S/1", "/covariance/8", "/observations", "/fit"}) {
    Json broken = doc;
    broken[Json::json_pointer(p)] = 1.5;
    // std::string + std::string: GCC 12's -Wrestrict misfires on "'" + std::string&&
    // (its bug 105329).
    const std::string want = std::string("'") + fieldName(Json::json_pointer(p)) + "' is a number";
    EXPECT_NE(refusal(broken).find(want), std::string::npos) << p << ": " << refusal(broken);
  }
  Json short_o = doc;
  short_o["O"].erase(2);
  EXPECT_NE(refusal(short_o).find("'O' has 2 elements; expected 3"), std::string::npos);
  Json integer_as_float = doc;
  integer_as_float["observations"][0]["samples"] = 200.0;
  EXPECT_NE(
      refusal(integer_as_float).find("'observations[0].samples' is a number; expected an integer"),
      std::string::npos)
      << refusal(integer_as_float);
}

TEST(CalibrationFile, UnknownVersionAndFormatAreRefused) {
  Json doc = goldenJson();
  doc["version"] = 2;
  EXPECT_NE(refusal(doc).find("'version' is 2"), std::string::npos) << refusal(doc);
  doc = goldenJson();
  doc["format"] = "imu_tk";
  EXPECT_NE(refusal(doc).find("not an icocal calibration file"), std::string::npos);
  doc = goldenJson();
  doc["model"] = "full-12";
  EXPECT_NE(refusal(doc).find("'model'"), std::string::npos);
  EXPECT_NE(refusal(Json::array()).find("expected an object"), std::string::npos);
}

TEST(CalibrationFile, NanAndInfinityAreRefused) {
  // A NaN that a JSON library wrote as null.
  Json doc = goldenJson();
  doc["S"][1][2] = nullptr;
  EXPECT_NE(refusal(doc).find("'S[1][2]' is null"), std::string::npos) << refusal(doc);
  doc = goldenJson();
  doc["observations"][4]["mean"][0] = nullptr;
  EXPECT_NE(refusal(doc).find("'observations[4].mean[0]' is null"), std::string::npos);
  // NaN, Infinity and overflowing literals in the text.
  std::string text = readText(kGoldenPath);
  const std::string needle = "\"d_efficiency\": 0.9987";
  const std::size_t at = text.find(needle);
  ASSERT_NE(at, std::string::npos);
  for (const char* bad : {"NaN", "Infinity", "-Infinity", "nan"}) {
    std::string t = text;
    t.replace(at, needle.size(), std::string("\"d_efficiency\": ") + bad);
    auto r = parseCalibrationFile(t, "x.icocal.json");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("NaN and Infinity"), std::string::npos) << r.error().message;
  }
  std::string t = text;
  t.replace(at, needle.size(), "\"d_efficiency\": 1e999");
  auto r = parseCalibrationFile(t, "x.icocal.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("overflow parsing '1e999'"), std::string::npos)
      << r.error().message;
}

TEST(CalibrationFile, InconsistentContentIsRefused) {
  Json doc = goldenJson();
  doc["S"][0][1] = 0.0022;  // S[1][0] stays 0.0021
  EXPECT_NE(refusal(doc).find("'S' is not symmetric"), std::string::npos) << refusal(doc);
  doc = goldenJson();
  doc["S"] = Json::array({{1.0, 0.0, 0.0}, {0.0, -1.0, 0.0}, {0.0, 0.0, 1.0}});
  EXPECT_NE(refusal(doc).find("positive definite"), std::string::npos) << refusal(doc);
  doc = goldenJson();
  doc["observations"][2]["mean"][0] = doc["observations"][2]["mean"][0].get<double>() + 0.01;
  EXPECT_NE(refusal(doc).find("'fit.residuals_g[2]' does not match"), std::string::npos)
      << refusal(doc);
  doc = goldenJson();
  doc["observations"].erase(11);
  EXPECT_NE(refusal(doc).find("'fit.observations' is 12 but 11"), std::string::npos)
      << refusal(doc);
  doc = goldenJson();
  doc["observations"][0]["target"] = 12;
  EXPECT_NE(refusal(doc).find("'observations[0].target' is 12; expected -1 to 11"),
            std::string::npos)
      << refusal(doc);
  doc = goldenJson();
  doc["sensor"]["vid"] = 70000;
  EXPECT_NE(refusal(doc).find("'sensor.vid'"), std::string::npos);
  doc = goldenJson();
  doc["created"] = "13/12/2026 05:30";
  EXPECT_NE(refusal(doc).find("'created'"), std::string::npos);
  doc = goldenJson();
  doc["created"] = "2026-12-13T05:30:00+01:00";
  EXPECT_NE(refusal(doc).find("ISO 8601 UTC"), std::string::npos);
  doc = goldenJson();
  doc["stderr"][3] = -1e-4;
  EXPECT_NE(refusal(doc).find("'stderr[3]' is negative"), std::string::npos) << refusal(doc);
  doc = goldenJson();
  doc["parameters"][0] = "Sxy";
  EXPECT_NE(refusal(doc).find("'parameters[0]'"), std::string::npos);
  doc = goldenJson();
  doc["observations"][1]["t_end"] = 0.0;
  EXPECT_NE(refusal(doc).find("before t_start"), std::string::npos) << refusal(doc);
  doc = goldenJson();
  doc["units"]["sensitivity_per_g"] = 0;
  EXPECT_NE(refusal(doc).find("'units.sensitivity_per_g' is not positive"), std::string::npos);
}

TEST(CalibrationFile, FilesThatAreNotCalibrationsAreRefused) {
  const std::string dir = testing::TempDir();
  auto missing = readCalibrationFile(dir + "nope.icocal.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("nope.icocal.json"), std::string::npos);
  EXPECT_FALSE(readCalibrationFile(dir).ok());
  const std::string empty = dir + "empty.icocal.json";
  std::ofstream(empty).close();
  EXPECT_NE(readCalibrationFile(empty).error().message.find("empty"), std::string::npos);
  auto truncated = parseCalibrationFile(readText(kGoldenPath).substr(0, 1000), "cut.icocal.json");
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().message.find("not valid JSON"), std::string::npos);
}

TEST(CalibrationFile, WriterRefusesWhatTheReaderWouldRefuseAndKeepsTheOldFile) {
  const std::string path = testing::TempDir() + "keep.icocal.json";
  const CalibrationFile good = goldenRecord();
  ASSERT_TRUE(writeCalibrationFile(path, good).ok());
  const std::string before = readText(path);
  CalibrationFile bad = good;
  bad.fit.calibration.S(0, 1) += 0.01;  // no longer symmetric
  auto status = writeCalibrationFile(path, bad);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message.find("'S' is not symmetric"), std::string::npos)
      << status.error().message;
  EXPECT_EQ(readText(path), before);
  EXPECT_FALSE(writeCalibrationFile(testing::TempDir() + "no/such/dir/x.icocal.json", good).ok());
}

TEST(CalibrationFile, MakeRefusesObservationsThatAreNotTheFits) {
  auto obs = simulatedObservations(5);
  auto fit = fitCalibration(obs);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  obs.pop_back();
  auto r = makeCalibrationFile(testSensor(), *fit, obs);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("12 residuals but 11"), std::string::npos) << r.error().message;
  FitResult nan_fit = *fit;
  nan_fit.covariance(2, 2) = NAN;
  EXPECT_FALSE(makeCalibrationFile(testSensor(), nan_fit, simulatedObservations(5)).ok());
}

TEST(CalibrationFile, CalibratedGAppliesUnitsThenModel) {
  const CalibrationFile f = goldenRecord();
  Sample s;
  s.axes = {300.0, -20.0, 100.0};
  const Vec3 v = Vec3(300.0, -20.0, 100.0) / 256.0;
  const Vec3 expected = f.fit.calibration.S * (v + f.fit.calibration.O);
  EXPECT_EQ(f.calibratedG(s), expected);
  CalibrationFile now = f;
  now.created = currentUtcIso8601();
  EXPECT_EQ(now.created.size(), 20u);
  EXPECT_TRUE(parseCalibrationFile(formatCalibrationFile(now)).ok()) << now.created;
}

}  // namespace
}  // namespace icocal
