// Files do not depend on the locale: the recorder, the C header, the observations CSV and the
// calibrated recording are byte-identical whether the process runs in the "C" locale or in
// de_DE.UTF-8 (decimal comma), as after setlocale(LC_ALL, "") on a German desktop.
// scripts/setup generates de_DE.UTF-8; without it the test fails and says so.
#include <gtest/gtest.h>

#include <unistd.h>
#include <clocale>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/recording.hpp"
#include "core/files/report.hpp"
#include "device/recorder.hpp"

#ifndef ICOCAL_CORE_TEST_DATA
#error "ICOCAL_CORE_TEST_DATA must name tests/data"
#endif

namespace icocal {
namespace {

constexpr const char* kGerman = "de_DE.UTF-8";

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs f with LC_ALL set to `locale`, then restores "C". Fails when the locale is missing.
void inLocale(const char* locale, const std::function<void()>& f) {
  ASSERT_NE(std::setlocale(LC_ALL, locale), nullptr)
      << "locale " << locale << " is not installed: run scripts/setup (it generates it)";
  f();
  std::setlocale(LC_ALL, "C");
}

std::string tempPath(const std::string& name) {
  return ::testing::TempDir() + "icocal_locale_" + std::to_string(::getpid()) + "_" + name;
}

TEST(Locale, GermanLocaleReallyWritesDecimalCommas) {
  // Without this the other tests would pass for the wrong reason.
  inLocale(kGerman, [] {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%.1f", 0.5);
    EXPECT_STREQ(buf, "0,5");
  });
}

std::string recordTo(const std::string& path) {
  DeviceInfo info;
  info.name = "locale test";
  info.transport = Transport::Serial;
  info.rate_hz = 3200.5;
  info.input.sensitivity = 256.25;
  info.input.zero = Vec3(0.5, -1.25, 2.75);
  info.input.range_g = 2.5;
  auto rec = CsvRecorder::create(path, info, true);
  EXPECT_TRUE(rec.ok()) << rec.error().message;
  if (!rec.ok()) return {};
  std::vector<Sample> samples(3);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].t = 0.0003125 * static_cast<double>(i) + 12.5;
    samples[i].axes = {12.5, -256.125, 1.0 / 3.0};
    samples[i].temperature = 23.625f;
  }
  samples[1].flags = kSampleSaturated | kSampleSequenceGap;
  EXPECT_TRUE(rec->write(samples).ok());
  EXPECT_TRUE(rec->close().ok());
  return slurp(path);
}

TEST(Locale, RecorderOutputIsTheSameUnderGermanLocale) {
  const std::string c_text = recordTo(tempPath("c.csv"));
  std::string de_text;
  inLocale(kGerman, [&] { de_text = recordTo(tempPath("de.csv")); });
  EXPECT_EQ(de_text, c_text);
  EXPECT_NE(c_text.find("# sensitivity_per_g: 256.25\n"), std::string::npos) << c_text;
  EXPECT_NE(c_text.find("t,x,y,z,temp,flags\n12.500000,12.5,-256.125,0.333333333,23.625,0\n"
                        "12.500312,12.5,-256.125,0.333333333,23.625,3\n"),
            std::string::npos)
      << c_text;
}

CalibrationFile golden() {
  auto f = readCalibrationFile(std::string(ICOCAL_CORE_TEST_DATA) + "/golden.icocal.json");
  EXPECT_TRUE(f.ok()) << f.error().message;
  return f.ok() ? *f : CalibrationFile{};
}

TEST(Locale, CHeaderAndObservationsAreTheSameUnderGermanLocale) {
  const CalibrationFile cal = golden();
  const std::string header = calibrationCHeader(cal);
  const std::string csv = observationsCsv(cal);
  inLocale(kGerman, [&] {
    EXPECT_EQ(calibrationCHeader(cal), header);
    EXPECT_EQ(observationsCsv(cal), csv);
  });
  EXPECT_NE(header.find("D-efficiency:  0.9987"), std::string::npos) << header;
}

TEST(Locale, CalibratedRecordingIsTheSameUnderGermanLocale) {
  const CalibrationFile cal = golden();
  const std::string in_path = tempPath("in.csv");
  {
    std::ofstream in(in_path);
    in << "t,x,y,z\n0.01,12.5,-3.25,250.75\n0.02,13.5,-2.25,251.75\n";
  }
  auto apply = [&](const std::string& out_path) {
    auto reader = RecordingReader::open(in_path);
    EXPECT_TRUE(reader.ok()) << reader.error().message;
    if (!reader.ok()) return std::string();
    auto done = applyCalibrationToRecording(cal, *reader, out_path);
    EXPECT_TRUE(done.ok()) << done.error().message;
    return slurp(out_path);
  };
  const std::string c_text = apply(tempPath("out_c.csv"));
  std::string de_text;
  inLocale(kGerman, [&] { de_text = apply(tempPath("out_de.csv")); });
  EXPECT_FALSE(c_text.empty());
  EXPECT_EQ(de_text, c_text);
}

// The HTML report is for people, but its inline SVG is not: a coordinate written "12,5" is
// two numbers to a browser, and the figures fall apart. Its figures are the same in both
// locales. (The verdict's reasons, text from core/capture/session.cpp, still follow the
// locale: "99,9 %" under de_DE.)
TEST(Locale, TheReportsFiguresAreTheSameUnderGermanLocale) {
  const CalibrationFile cal = golden();
  auto figures = [&] {
    const std::string html = calibrationReportHtml(cal, "golden.icocal.json");
    std::string svg;
    for (std::size_t at = html.find("<svg"); at != std::string::npos;
         at = html.find("<svg", at + 1)) {
      const std::size_t end = html.find("</svg>", at);
      if (end == std::string::npos) break;
      svg += html.substr(at, end + 6 - at) + "\n";
    }
    return svg;
  };
  const std::string c_svg = figures();
  std::string de_svg;
  inLocale(kGerman, [&] { de_svg = figures(); });
  ASSERT_NE(c_svg.find("<svg"), std::string::npos);
  EXPECT_NE(c_svg.find("."), std::string::npos);  // it has decimals to lose
  EXPECT_EQ(de_svg, c_svg);
}

}  // namespace
}  // namespace icocal
