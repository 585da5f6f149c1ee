// The GENEActiv .bin reader on the two sample files (formats.md §4), sample for sample against
// scikit-digital-health's decoding, and on damaged and generated files written here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/files/geneactiv_reader.hpp"

namespace icocal {
namespace {

namespace fs = std::filesystem;
const std::string kDir = ICOCAL_TEST_DATA_DIR;
const std::string kGgirRead = kDir + "/ggirread_GENEActiv_testfile.bin";
const std::string kSkdh = kDir + "/skdh_gnactv_sample.bin";
const std::string kSkdhRef = kDir + "/skdh_gnactv_sample.reference.csv";
// 2013-05-30 10:12:54.500 local (GMT +01:00) and 2019-05-21 16:16:43.500 local (GMT −04:00).
constexpr double kGgirReadPage0Local = 1369908774.5;
constexpr double kSkdhPage0Local = 1558455403.5;

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("icocal_gnactv_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

struct Decoded {
  std::unique_ptr<GeneActivReader> reader;
  std::vector<Sample> samples;
};

Decoded decode(const std::string& path) {
  Decoded d;
  auto r = GeneActivReader::open(path);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (!r.ok()) return d;
  d.reader = std::move(r.value());
  std::vector<Sample> block;
  while (d.reader->readBlock(block)) d.samples.insert(d.samples.end(), block.begin(), block.end());
  return d;
}

double norm(const Sample& s) {
  return std::sqrt(s.axes[0] * s.axes[0] + s.axes[1] * s.axes[1] + s.axes[2] * s.axes[2]);
}

// The byte offset of the n-th (0-based) occurrence of `what` in `s`.
std::size_t nth(const std::string& s, const std::string& what, int n) {
  std::size_t at = 0;
  for (int i = 0; i <= n; ++i) {
    at = s.find(what, i == 0 ? 0 : at + 1);
    if (at == std::string::npos) return at;
  }
  return at;
}

TEST(GeneActiv, ExactRateOfTheWrittenFrequency) {
  EXPECT_EQ(GeneActivReader::exactRate(85.7), 600.0 / 7.0);
  EXPECT_EQ(GeneActivReader::exactRate(50.0), 50.0);
  EXPECT_EQ(GeneActivReader::exactRate(33.3), 100.0 / 3.0);
  EXPECT_EQ(GeneActivReader::exactRate(12.5), 12.5);
  EXPECT_EQ(GeneActivReader::exactRate(99.9), 99.9);  // no 600/k rounds to it
}

TEST(GeneActiv, GgirReadSampleFileDecodesToItsReferenceValues) {
  Decoded d = decode(kGgirRead);
  ASSERT_TRUE(d.reader);
  const RecordingInfo& info = d.reader->info();
  EXPECT_EQ(info.format, RecordingFormat::kGeneActivBin);
  EXPECT_EQ(info.device, "GENEActiv 1.1");
  EXPECT_EQ(info.serial, "012967");
  EXPECT_EQ(info.firmware.rfind("Ver1.30", 0), 0u) << info.firmware;
  EXPECT_EQ(info.rate_hz, 600.0 / 7.0);  // "85.7 Hz" kept exact
  EXPECT_DOUBLE_EQ(info.range_g, 8.0);
  ASSERT_TRUE(info.utc_offset_s.has_value());
  EXPECT_EQ(*info.utc_offset_s, 3600);
  EXPECT_TRUE(info.axes_in_g);
  EXPECT_EQ(d.reader->gains(), (std::array<int, 3>{25875, 25734, 25538}));
  EXPECT_EQ(d.reader->offsets(), (std::array<int, 3>{439, -662, -3056}));
  EXPECT_EQ(d.reader->pageRate(), 600.0 / 7.0);

  const ReadCounts& c = d.reader->counts();
  // 16 whole pages and the 231 whole samples of the truncated 17th (2781 hex digits).
  ASSERT_EQ(d.samples.size(), 4800u + 231u);
  EXPECT_TRUE(c.truncated_tail);
  EXPECT_EQ(c.damaged_blocks, 0u);
  EXPECT_EQ(c.gaps, 0u);
  EXPECT_FLOAT_EQ(c.temperature_min, 21.5f);
  EXPECT_FLOAT_EQ(c.temperature_max, 23.1f);

  const double first[3][3] = {{0.740522, 0.014067, -0.643903},
                              {0.609121, 0.247222, -0.812280},
                              {0.647768, 0.235564, -0.780954}};
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(d.samples[i].axes[a], first[i][a], 5e-7);
  // Exactly: (196·100 − 439) / 25875.
  EXPECT_DOUBLE_EQ(d.samples[0].axes[0], (19600.0 - 439.0) / 25875.0);

  // Times: the first Page Time (not the header's Start Time, 5 s earlier), UTC = local − 1 h;
  // the pages are 300 · 7/600 = 3.5 s apart, which page-anchored and continuous times agree on.
  EXPECT_DOUBLE_EQ(d.samples[0].t, kGgirReadPage0Local - 3600);
  EXPECT_NEAR(d.samples[4799].t, kGgirReadPage0Local + 52.5 + 299 * 7.0 / 600.0 - 3600, 1e-6);
  EXPECT_NEAR(d.samples[4800].t, kGgirReadPage0Local + 56.0 - 3600, 1e-6);
  for (std::size_t i = 1; i < d.samples.size(); ++i)
    ASSERT_NEAR(d.samples[i].t - d.samples[i - 1].t, 7.0 / 600.0, 1e-6) << i;

  double mean = 0;
  for (std::size_t i = 0; i < 4800; ++i) mean += norm(d.samples[i]);
  EXPECT_NEAR(mean / 4800, 1.01976, 5e-6);
}

TEST(GeneActiv, SkdhSampleFileMatchesItsReferenceSampleForSample) {
  Decoded d = decode(kSkdh);
  ASSERT_TRUE(d.reader);
  const RecordingInfo& info = d.reader->info();
  EXPECT_EQ(info.serial, "051386");
  EXPECT_EQ(info.rate_hz, 50.0);
  ASSERT_TRUE(info.utc_offset_s.has_value());
  EXPECT_EQ(*info.utc_offset_s, -4 * 3600);
  ASSERT_EQ(d.samples.size(), 900u);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(c.damaged_blocks, 0u);
  EXPECT_FALSE(c.truncated_tail);
  EXPECT_FLOAT_EQ(c.temperature_min, 28.1f);
  EXPECT_FLOAT_EQ(c.temperature_max, 29.1f);
  // Page 1 starts 6.5 s after page 0, not 6.0 s: a 0.5 s gap, reported and flagged.
  EXPECT_EQ(c.gaps, 1u);
  ASSERT_EQ(c.gap_list.size(), 1u);
  EXPECT_NE(c.gap_list[0].reason.find("page time 0.500 s later"), std::string::npos)
      << c.gap_list[0].reason;
  EXPECT_TRUE(d.samples[300].afterGap());
  EXPECT_FALSE(d.samples[600].afterGap());

  const double first[3][3] = {{-0.880495, 0.197549, 0.040235},
                              {-0.821722, 0.240759, 0.072456},
                              {-0.813886, 0.134698, 0.036208}};
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(d.samples[i].axes[a], first[i][a], 5e-7);
  double mean = 0;
  for (const Sample& s : d.samples) mean += norm(s);
  EXPECT_NEAR(mean / 900, 1.04102, 5e-6);
  // The last sample, page-anchored: 16:16:56 + 299/50 s.
  EXPECT_NEAR(d.samples.back().t, kSkdhPage0Local + 18.48 + 4 * 3600, 1e-6);

  // The reference: time (Unix s of the local clock), ax, ay, az (g, 4 decimals), temperature.
  std::ifstream ref(kSkdhRef);
  std::string line;
  ASSERT_TRUE(std::getline(ref, line));
  EXPECT_EQ(line, "time,ax,ay,az,temperature");
  std::size_t i = 0;
  double worst_t = 0, worst_a = 0;
  while (std::getline(ref, line)) {
    ASSERT_LT(i, d.samples.size());
    std::istringstream row(line);
    double v[5];
    char comma;
    row >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3] >> comma >> v[4];
    ASSERT_TRUE(row) << line;
    const Sample& s = d.samples[i];
    // Back to the local clock the reference uses.
    worst_t = std::max(worst_t, std::abs(s.t + *info.utc_offset_s - v[0]));
    for (int a = 0; a < 3; ++a) {
      // Exact at the reference's rounding: our value rounded to 4 decimals is its value.
      EXPECT_NEAR(std::round(s.axes[a] * 1e4) / 1e4, v[1 + a], 1e-9) << "sample " << i;
      worst_a = std::max(worst_a, std::abs(s.axes[a] - v[1 + a]));
    }
    EXPECT_NEAR(s.temperature, v[4], 1e-5) << i;
    ++i;
  }
  EXPECT_EQ(i, 900u);
  RecordProperty("worst_time_difference_s", std::to_string(worst_t));
  RecordProperty("worst_axis_difference_g", std::to_string(worst_a));
  std::printf("vs skdh: worst time difference %.3g s, worst axis difference %.3g g\n", worst_t,
              worst_a);
  EXPECT_LE(worst_t, 0.020);
  EXPECT_LE(worst_a, 0.00005 + 1e-12);
}

// The skdh file with page 1 damaged in a given way: its 300 samples are lost, counted with the
// page's offset, and pages 0 and 2 are read as before.
void expectPageOneSkipped(const std::string& bytes, const std::string& name,
                          const std::string& reason_part) {
  const std::string path = tmp(name);
  spit(path, bytes);
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(d.samples.size(), 600u) << name;
  ASSERT_GE(c.damaged_blocks, 1u) << name;
  EXPECT_NE(c.damaged[0].reason.find(reason_part), std::string::npos)
      << name << ": " << c.damaged[0].reason;
  EXPECT_EQ(c.damaged[0].index, 1u) << name;
  // Page 2 is flagged as after a gap, at its own time.
  ASSERT_EQ(c.gaps, 1u) << name;
  EXPECT_EQ(c.gap_list[0].reason, "damaged page") << name;
  EXPECT_TRUE(d.samples[300].afterGap());
  EXPECT_NEAR(d.samples[300].t, kSkdhPage0Local + 12.5 + 4 * 3600, 1e-6);
  fs::remove(path);
}

TEST(GeneActiv, ABadPageIsSkippedCountedAndReadingResumesAtTheNextPage) {
  const std::string orig = slurp(kSkdh);
  const std::size_t page1 = nth(orig, "Recorded Data", 1);
  ASSERT_NE(page1, std::string::npos);
  const std::size_t data1 = nth(orig, "Measurement Frequency:50.0", 1);
  const std::size_t hex1 = orig.find('\n', data1) + 1;

  std::string bad_hex = orig;
  bad_hex[hex1 + 1000] = 'G';
  expectPageOneSkipped(bad_hex, "badhex.bin", "character 1001 is not a hex digit");

  std::string short_line = orig;
  short_line.erase(hex1 + 100, 12);
  expectPageOneSkipped(short_line, "short.bin", "3588 characters, not 3600");

  std::string no_title = orig;
  no_title.replace(page1, 13, "Recorded Dat4");
  expectPageOneSkipped(no_title, "title.bin", "belong to no page");

  std::string bad_time = orig;
  const std::size_t time1 = nth(orig, "Page Time:", 1);
  bad_time.replace(time1 + 10, 4, "20x9");
  expectPageOneSkipped(bad_time, "time.bin", "Page Time");

  std::string repeated = orig;
  const std::size_t seq1 = nth(orig, "Sequence Number:1", 0);
  repeated.replace(seq1, 17, "Sequence Number:0");
  expectPageOneSkipped(repeated, "seq.bin", "sequence number 0 does not follow 0");
}

TEST(GeneActiv, AFileCutInsideAPageKeepsItsWholeSamples) {
  const std::string orig = slurp(kSkdh);
  const std::size_t data2 = nth(orig, "Measurement Frequency:50.0", 2);
  const std::size_t hex2 = orig.find('\n', data2) + 1;
  const std::string path = tmp("cut.bin");
  spit(path, orig.substr(0, hex2 + 12 * 37 + 5));  // 37 whole samples and 5 digits
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  EXPECT_EQ(d.samples.size(), 600u + 37u);
  EXPECT_TRUE(d.reader->counts().truncated_tail);
  EXPECT_EQ(d.reader->counts().damaged_blocks, 0u);

  spit(path, orig.substr(0, nth(orig, "Page Time:", 2) + 5));  // cut in a page header
  Decoded h = decode(path);
  ASSERT_TRUE(h.reader);
  EXPECT_EQ(h.samples.size(), 600u);
  EXPECT_TRUE(h.reader->counts().truncated_tail);
  fs::remove(path);
}

TEST(GeneActiv, AHeaderWithoutCalibrationIsRefused) {
  std::string orig = slurp(kSkdh);
  const std::size_t at = orig.find("y gain:");
  orig.replace(at, 7, "y gian:");
  const std::string path = tmp("nocal.bin");
  spit(path, orig);
  auto r = GeneActivReader::open(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("'y gain'"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(path), std::string::npos);
  fs::remove(path);
}

// A generated file: 85.7 Hz pages with extreme and negative counts, a sequence jump, and
// sections moved by an extra free-text line (found by title, not line number).
std::string header(const std::string& tz) {
  return "Device Identity\r\nDevice Unique Serial Code:999999\r\nDevice Type:GENEActiv\r\n"
         "Device Model:1.2\r\nDevice Firmware Version:Ver9\r\n\r\nConfiguration Info\r\n"
         "Measurement Frequency:85.7 Hz\r\nStart Time:2020-01-01 00:00:00:000\r\nTime Zone:" +
         tz +
         "\r\n\r\nSubject Info\r\nSubject Notes:two\r\nlines of notes\r\n\r\n"
         "Calibration Data\r\nx gain:25600\r\nx offset:0\r\ny gain:12800\r\ny offset:-100\r\n"
         "z gain:25600\r\nz offset:100\r\nVolts:300\r\nLux:800\r\n\r\nMemory Status\r\n"
         "Number of Pages:999\r\n\r\n";
}

std::string page(int seq, const std::string& time, const std::string& hex_sample) {
  std::string data;
  for (int i = 0; i < 300; ++i) data += hex_sample;
  return "Recorded Data\r\nDevice Unique Serial Code:999999\r\nSequence Number:" +
         std::to_string(seq) + "\r\nPage Time:" + time +
         "\r\nUnassigned:\r\nTemperature:25.0\r\nBattery voltage:4.0\r\n"
         "Device Status:Recording\r\nMeasurement Frequency:85.7\r\n" +
         data + "\r\n";
}

TEST(GeneActiv, SignExtensionExactRateAndSequenceJumpOnAGeneratedFile) {
  // x = 0x800 (−2048), y = 0x7FF (2047), z = 0xFFF (−1); then x = 0x001, y = 0x000, z = 0x801.
  const std::string path = tmp("gen.bin");
  spit(path, header("GMT +05:30") + page(0, "2020-01-01 00:00:05:000", "8007FFFFF000") +
                 page(1, "2020-01-01 00:00:08:500", "001000801004") +
                 page(4, "2020-01-01 00:00:19:000", "001000801004"));
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  EXPECT_EQ(d.reader->info().device, "GENEActiv 1.2");
  EXPECT_EQ(*d.reader->info().utc_offset_s, 5 * 3600 + 30 * 60);
  ASSERT_EQ(d.samples.size(), 900u);
  EXPECT_DOUBLE_EQ(d.samples[0].axes[0], -2048 * 100.0 / 25600);
  EXPECT_DOUBLE_EQ(d.samples[0].axes[1], (2047 * 100.0 + 100) / 12800);
  EXPECT_DOUBLE_EQ(d.samples[0].axes[2], (-100.0 - 100) / 25600);
  EXPECT_TRUE(d.samples[0].saturated());
  EXPECT_DOUBLE_EQ(d.samples[300].axes[0], 100.0 / 25600);
  EXPECT_DOUBLE_EQ(d.samples[300].axes[2], (-2047 * 100.0 - 100) / 25600);
  EXPECT_FALSE(d.samples[300].saturated());
  const double t0 = 1577836805.0 - 19800;  // 2020-01-01 00:00:05 at +05:30
  EXPECT_DOUBLE_EQ(d.samples[0].t, t0);
  // 600/7 Hz: sample 299 at 299 · 7/600 s, and page 1 where page 0 predicts it (no gap).
  EXPECT_NEAR(d.samples[299].t, t0 + 299 * 7.0 / 600.0, 1e-9);
  EXPECT_FALSE(d.samples[300].afterGap());
  // Pages 2 and 3 are missing: the sequence jump is a gap.
  const ReadCounts& c = d.reader->counts();
  ASSERT_EQ(c.gaps, 1u);
  EXPECT_EQ(c.gap_list[0].reason, "sequence jumps from 1 to 4");
  EXPECT_TRUE(d.samples[600].afterGap());
  EXPECT_DOUBLE_EQ(d.samples[600].t, t0 + 14.0);
  fs::remove(path);
}

}  // namespace
}  // namespace icocal
