// Exports: the C header is compiled by the C compiler and run against the core's calibration;
// the observations CSV is read back by RecordingReader.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/recording.hpp"
#include "core/files/report.hpp"

#ifndef ICOCAL_TEST_DATA_DIR
#error "ICOCAL_TEST_DATA_DIR must name tests/data"
#endif
#ifndef ICOCAL_TEST_C_COMPILER
#error "ICOCAL_TEST_C_COMPILER must name the C compiler"
#endif

namespace icocal {
namespace {

CalibrationFile golden() {
  auto f = readCalibrationFile(std::string(ICOCAL_TEST_DATA_DIR) + "/golden.icocal.json");
  EXPECT_TRUE(f.ok()) << f.error().message;
  return *f;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

std::string runAndCapture(const std::string& command) {
  std::string out;
  FILE* p = ::popen(command.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = ::pclose(p);
  EXPECT_EQ(status, 0) << command << "\n" << out;
  return out;
}

TEST(Export, CHeaderCarriesProvenance) {
  const std::string h = calibrationCHeader(golden());
  EXPECT_NE(h.find("Device:        ADXL345 wrist \"left\""), std::string::npos) << h;
  EXPECT_NE(h.find("VID:PID 0483:5750, serial SN-000123"), std::string::npos) << h;
  EXPECT_NE(h.find("Calibrated:    2026-12-13T05:30:00Z"), std::string::npos) << h;
  EXPECT_NE(h.find("D-efficiency:  0.9987"), std::string::npos) << h;
  EXPECT_NE(h.find("0.31 mg after"), std::string::npos) << h;
  EXPECT_NE(h.find("static const float ICOCAL_S[3][3]"), std::string::npos);
  EXPECT_NE(h.find("{1.01230001f, 0.00209999993f, -0.00120000006f}"), std::string::npos) << h;
}

// Compiles the header as strict C99 into a program that calibrates raw samples, and compares
// its output with the core's (single precision in firmware, so to float accuracy).
TEST(Export, CHeaderCompilesAsC99AndMatchesTheCore) {
  CalibrationFile f = golden();
  f.sensor.name = "evil */ #error injected";  // must not end the comment
  f.sensor.input.zero = Vec3(32768.0, 32768.0, 32768.0);
  const std::string dir = testing::TempDir();
  writeText(dir + "wrist_cal.h", calibrationCHeader(f, "WRIST_L"));
  writeText(dir + "apply_main.c",
            "#include <stdio.h>\n"
            "#include \"wrist_cal.h\"\n"
            "int main(void) {\n"
            "  static const float raw[4][3] = {{32768, 32768, 33024}, {33024, 32768, 32768},\n"
            "                                  {32600, 32900, 32500}, {0, 65535, 12345}};\n"
            "  int k;\n"
            "  for (k = 0; k < 4; ++k) {\n"
            "    float a[3];\n"
            "    wrist_l_apply(raw[k], a);\n"
            "    printf(\"%.9g %.9g %.9g\\n\", a[0], a[1], a[2]);\n"
            "  }\n"
            "  return 0;\n"
            "}\n");
  const std::string exe = dir + "apply_main";
  runAndCapture(std::string(ICOCAL_TEST_C_COMPILER) +
                " -std=c99 -pedantic -Wall -Wextra -Werror -o " + exe + " " + dir +
                "apply_main.c 2>&1");
  std::istringstream out(runAndCapture(exe));
  const double raw[4][3] = {
      {32768, 32768, 33024}, {33024, 32768, 32768}, {32600, 32900, 32500}, {0, 65535, 12345}};
  for (const auto& r : raw) {
    Sample s;
    s.axes = {r[0], r[1], r[2]};
    const Vec3 expected = f.calibratedG(s);
    Vec3 got;
    ASSERT_TRUE(out >> got(0) >> got(1) >> got(2));
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(got(i), expected(i), 1e-5 * std::max(1.0, std::abs(expected(i)))) << i;
  }
}

// With a temperature term the header carries K and T0 and its apply function takes the
// temperature (firmware written for a file without K then does not compile, instead of silently
// leaving the term out); compiled and compared with the core as above.
TEST(Export, CHeaderWithATemperatureTermTakesTheTemperature) {
  CalibrationFile f = golden();
  f.sensor.input.zero = Vec3(32768.0, 32768.0, 32768.0);
  f.temperature = TemperatureTerm{Vec3(0.8e-3, -1.1e-3, 0.45e-3), 27.5, Vec3::Constant(1e-5)};
  const std::string h = calibrationCHeader(f, "WRIST_T");
  EXPECT_NE(h.find("a = S (v + O + K (t - T0))"), std::string::npos) << h;
  EXPECT_NE(h.find("static const float WRIST_T_K[3] = {0.00079999998f, -0.00109999999f, "
                   "0.000449999992f}; /* g/degC */"),
            std::string::npos)
      << h;
  EXPECT_NE(h.find("#define WRIST_T_T0_C 27.5f"), std::string::npos) << h;
  const std::string dir = testing::TempDir();
  writeText(dir + "wrist_t_cal.h", h);
  writeText(dir + "apply_t_main.c",
            "#include <stdio.h>\n"
            "#include \"wrist_t_cal.h\"\n"
            "int main(void) {\n"
            "  static const float raw[3][3] = {{32768, 32768, 33024}, {33024, 32768, 32768},\n"
            "                                  {32600, 32900, 32500}};\n"
            "  static const float t[3] = {15.0f, 27.5f, 38.25f};\n"
            "  int k;\n"
            "  for (k = 0; k < 3; ++k) {\n"
            "    float a[3];\n"
            "    wrist_t_apply(raw[k], t[k], a);\n"
            "    printf(\"%.9g %.9g %.9g\\n\", a[0], a[1], a[2]);\n"
            "  }\n"
            "  return 0;\n"
            "}\n");
  const std::string exe = dir + "apply_t_main";
  runAndCapture(std::string(ICOCAL_TEST_C_COMPILER) +
                " -std=c99 -pedantic -Wall -Wextra -Werror -o " + exe + " " + dir +
                "apply_t_main.c 2>&1");
  std::istringstream out(runAndCapture(exe));
  const double raw[3][3] = {{32768, 32768, 33024}, {33024, 32768, 32768}, {32600, 32900, 32500}};
  const float t[3] = {15.0f, 27.5f, 38.25f};
  for (int k = 0; k < 3; ++k) {
    Sample s;
    s.axes = {raw[k][0], raw[k][1], raw[k][2]};
    s.temperature = t[k];
    const Vec3 expected = f.calibratedG(s);
    Vec3 got;
    ASSERT_TRUE(out >> got(0) >> got(1) >> got(2));
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(got(i), expected(i), 1e-5 * std::max(1.0, std::abs(expected(i)))) << k << i;
  }
}

// The observations' residual column includes the temperature term when the file has one.
TEST(Export, ObservationsCsvResidualsIncludeTheTemperatureTerm) {
  CalibrationFile f = golden();
  f.temperature = TemperatureTerm{Vec3(2e-3, 0, 0), 20.0, Vec3::Zero()};
  for (Observation& o : f.observations) o.temperature = 30.0;  // 20 mg on x
  std::istringstream in(observationsCsv(f));
  std::string line;
  std::size_t row = 0;
  double largest_change_mg = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("target,", 0) == 0) continue;
    const double residual_mg = std::stod(line.substr(line.rfind(',') + 1));
    const Observation& o = f.observations[row++];
    EXPECT_NEAR(residual_mg, 1000 * (f.calibratedFromG(o.mean, 30.0).norm() - 1.0), 1e-9);
    largest_change_mg =
        std::max(largest_change_mg,
                 std::abs(residual_mg - 1000 * (f.fit.calibration.apply(o.mean).norm() - 1.0)));
  }
  EXPECT_EQ(row, f.observations.size());
  EXPECT_GT(largest_change_mg, 10.0);  // the poses along x see the 20 mg
}

TEST(Export, CPrefixMustBeAnIdentifier) {
  EXPECT_TRUE(isValidCPrefix("ICOCAL"));
  EXPECT_TRUE(isValidCPrefix("_WRIST_2"));
  EXPECT_FALSE(isValidCPrefix(""));
  EXPECT_FALSE(isValidCPrefix("2WRIST"));
  EXPECT_FALSE(isValidCPrefix("wrist"));
  EXPECT_FALSE(isValidCPrefix("A-B"));
  EXPECT_FALSE(isValidCPrefix(std::string(33, 'A')));
}

TEST(Export, ObservationsCsvReadsBackExactly) {
  const CalibrationFile f = golden();
  const std::string path = testing::TempDir() + "observations.csv";
  writeText(path, observationsCsv(f));
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->layout().temperature_column, 13);
  EXPECT_EQ(r->layout().time_column, -1);  // t_start is not a time column: t = row index
  Sample s;
  std::size_t k = 0;
  while (r->next(s)) {
    ASSERT_LT(k, f.observations.size());
    const Observation& o = f.observations[k];
    EXPECT_EQ(s.axes[0], o.mean(0));
    EXPECT_EQ(s.axes[1], o.mean(1));
    EXPECT_EQ(s.axes[2], o.mean(2));
    EXPECT_EQ(std::isnan(s.temperature), std::isnan(o.temperature)) << k;
    if (!std::isnan(o.temperature)) {
      EXPECT_FLOAT_EQ(s.temperature, float(o.temperature));
    }
    ++k;
  }
  EXPECT_EQ(k, f.observations.size());
  EXPECT_EQ(r->malformedCount(), 0u);

  // Every other column, parsed by hand, to the last bit.
  std::istringstream in(observationsCsv(f));
  std::string line;
  std::size_t row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("target,", 0) == 0) continue;
    std::vector<std::string> v;
    std::stringstream ls(line);
    for (std::string field; std::getline(ls, field, ',');) v.push_back(field);
    if (line.back() == ',') v.push_back("");
    ASSERT_EQ(v.size(), 15u) << line;
    const Observation& o = f.observations[row];
    EXPECT_EQ(std::stoi(v[0]), o.target);
    EXPECT_EQ(std::strtod(v[5].c_str(), nullptr), o.covariance(0, 1));
    EXPECT_EQ(std::strtod(v[9].c_str(), nullptr), o.covariance(2, 2));
    EXPECT_EQ(std::stoul(v[10]), o.samples);
    EXPECT_EQ(std::strtod(v[12].c_str(), nullptr), o.t_end);
    EXPECT_NEAR(std::strtod(v[14].c_str(), nullptr), f.fit.residuals_g[row] * 1000.0, 1e-12);
    ++row;
  }
  EXPECT_EQ(row, f.observations.size());
}

TEST(Report, VerdictFollowsTheSessionThresholds) {
  const CalibrationFile good = golden();
  const Verdict v = judgeCalibration(good);
  EXPECT_TRUE(v.good_enough);
  EXPECT_EQ(v.reasons.back(), "Note: pose 7 was held for only 0.8 s");

  CalibrationFile poor_design = good;
  poor_design.fit.design.d_efficiency = 0.62;
  const Verdict d = judgeCalibration(poor_design);
  EXPECT_FALSE(d.good_enough);
  ASSERT_FALSE(d.reasons.empty());
  EXPECT_NE(d.reasons[0].find("D-efficiency 62.0 % is below 90 %"), std::string::npos)
      << d.reasons[0];

  CalibrationFile uncertain = good;
  uncertain.fit.standard_errors(7) = 0.0051;  // Oy
  const Verdict u = judgeCalibration(uncertain);
  EXPECT_FALSE(u.good_enough);
  ASSERT_FALSE(u.reasons.empty());
  EXPECT_NE(u.reasons[0].find("Standard error of Oy is 5.10 mg (limit 2.0 mg)"), std::string::npos)
      << u.reasons[0];

  CalibrationFile scattered = good;
  for (double& r : scattered.fit.residuals_g) r = 0.012;
  const Verdict s = judgeCalibration(scattered);
  EXPECT_FALSE(s.good_enough);
  EXPECT_NE(s.reasons[0].find("Residual RMS 12.00 mg is over 10.0 mg"), std::string::npos)
      << s.reasons[0];
}

TEST(Report, PageEscapesDeviceStringsAndShowsUnitsAndUncertainty) {
  CalibrationFile f = golden();
  f.sensor.name = "<script>alert(1)</script> & co";
  const std::string html = calibrationReportHtml(f, "x.icocal.json");
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"), std::string::npos);
  EXPECT_NE(html.find("<td>Oz</td><td class=\"num\">120.400</td><td class=\"num\">&plusmn; "
                      "0.250</td><td>mg</td>"),
            std::string::npos);
  EXPECT_NE(html.find("Verdict: good enough to use"), std::string::npos);
  // One bar per pose, one pose dot per pose on each disc it touches.
  std::size_t bars = 0;
  for (std::size_t at = 0; (at = html.find("class=\"bar\"", at)) != std::string::npos; ++at) ++bars;
  EXPECT_EQ(bars, f.observations.size());
  f.fit.design.d_efficiency = 0.5;
  EXPECT_NE(calibrationReportHtml(f).find("not good enough"), std::string::npos);
}

// A free-living calibration's report shows its temperature term, held terms and sources, and
// draws each observation's direction with the temperature term.
TEST(Report, ShowsTheTemperatureTermHeldTermsAndSources) {
  CalibrationFile f = golden();
  f.temperature = TemperatureTerm{Vec3(0.8e-3, -1.1e-3, 0.45e-3), 27.5, Vec3(5e-5, 6e-5, 7e-5)};
  f.fit.held = kHoldCrossAxis;
  f.fit.model = "offset-scale-6";
  f.sources = {CalibrationSource{"free-living", "wrist.cwa", 46556, 168.0}};
  const std::string html = calibrationReportHtml(f, "x.icocal.json");
  EXPECT_NE(html.find("a = S (v + O + K (T &minus; T0))"), std::string::npos);
  EXPECT_NE(html.find("offset-scale-6"), std::string::npos);
  EXPECT_NE(html.find("<td>Kx</td><td class=\"num\">0.800</td><td class=\"num\">&plusmn; "
                      "0.050</td><td>mg/&deg;C</td>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("<td>T0</td><td class=\"num\">27.50</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>Sxy</td><td class=\"num\">0.002100</td><td class=\"num\">held, "
                      "not fitted</td>"),
            std::string::npos);
  EXPECT_NE(html.find("Source: free-living recording"), std::string::npos);
  EXPECT_NE(html.find("wrist.cwa, 46556 still epochs, 168.0 h"), std::string::npos);
}

}  // namespace
}  // namespace icocal
