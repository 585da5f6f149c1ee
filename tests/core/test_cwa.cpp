// The .cwa reader and writer on real files on disk: the shared sample files against their
// reference values (shared/docs/formats.md §4) and skdh's decoding, the GGIRread corrupt-block
// file against its clean twin, files written by CwaWriter and read back, and files damaged on
// purpose (a missing block, a failed checksum, a cut tail, garbage).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/files/cwa_format.hpp"
#include "core/files/cwa_reader.hpp"
#include "core/files/cwa_writer.hpp"

namespace icocal {
namespace {

const std::string kData = ICOCAL_TEST_DATA_DIR;

struct Decoded {
  std::vector<Sample> samples;
  std::vector<std::array<float, 3>> gyro;
};

Decoded readAll(CwaReader& r) {
  Decoded d;
  std::vector<Sample> block;
  while (r.readBlock(block)) {
    EXPECT_FALSE(block.empty());
    d.samples.insert(d.samples.end(), block.begin(), block.end());
    const auto g = r.gyro();
    d.gyro.insert(d.gyro.end(), g.begin(), g.end());
  }
  EXPECT_TRUE(block.empty());
  EXPECT_FALSE(r.readError().has_value());
  EXPECT_EQ(r.counts().samples, d.samples.size());
  return d;
}

Decoded readPath(const std::string& path, ReaderOptions options = {},
                 std::unique_ptr<CwaReader>* keep = nullptr) {
  auto r = CwaReader::open(path, options);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (!r.ok()) return {};
  Decoded d = readAll(**r);
  if (keep) *keep = std::move(*r);
  return d;
}

double meanNorm(const std::vector<Sample>& s) {
  double sum = 0;
  for (const Sample& x : s) sum += std::hypot(x.axes[0], x.axes[1], x.axes[2]);
  return sum / double(s.size());
}

std::vector<unsigned char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spill(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string tempPath(const std::string& name) {
  return testing::TempDir() + "icocal_cwa_" + name;
}

// The time of the first sample must not depend on the model by more than this (formats.md
// §4: the anchor-interpolation value to 0.1 ms).
constexpr double kRefTimeTol = 0.0005;

TEST(Cwa, Ax3SampleFileDecodesToItsReferenceValues) {
  std::unique_ptr<CwaReader> r;
  const Decoded d = readPath(kData + "/ggirread_ax3_testfile.cwa", {}, &r);
  ASSERT_EQ(d.samples.size(), 17400u);
  const RecordingInfo& info = r->info();
  EXPECT_EQ(info.format, RecordingFormat::kCwa);
  EXPECT_EQ(info.device, "AX3");
  EXPECT_EQ(info.serial, "39434");
  EXPECT_EQ(info.firmware, "44");
  EXPECT_EQ(r->sessionId(), 26u);
  EXPECT_EQ(info.rate_hz, 100.0);
  EXPECT_EQ(info.range_g, 8.0);
  EXPECT_TRUE(info.axes_in_g);
  EXPECT_TRUE(info.unix_time);
  EXPECT_FALSE(info.has_gyroscope);
  EXPECT_NE(info.description.find("packed 10-bit"), std::string::npos) << info.description;
  ASSERT_EQ(info.metadata.size(), 2u);
  EXPECT_EQ(info.metadata[0], std::make_pair(std::string("_p"), std::string("right wrist")));
  EXPECT_EQ(info.metadata[1], std::make_pair(std::string("_sc"), std::string("26")));

  const ReadCounts& c = r->counts();
  EXPECT_EQ(c.damaged_blocks, 0u);
  EXPECT_EQ(c.gaps, 0u);
  EXPECT_FALSE(c.truncated_tail);
  EXPECT_EQ(c.bytes_read, 75264u);
  EXPECT_EQ(c.total_bytes, 75264u);
  // raw 258–261 with raw × 75/256 − 50.
  EXPECT_FLOAT_EQ(c.temperature_min, float(258 * 75.0 / 256 - 50));
  EXPECT_FLOAT_EQ(c.temperature_max, float(261 * 75.0 / 256 - 50));

  const double first[3][3] = {{0.328125, 0.984375, 0.203125},
                              {0.828125, -0.359375, -0.375000},
                              {0.875000, -0.390625, -0.390625}};
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_EQ(d.samples[i].axes[a], first[i][a]) << i << "," << a;
  EXPECT_NEAR(meanNorm(d.samples), 0.98164, 5e-6);
  EXPECT_NEAR(d.samples.front().t, 1551178505.9858, kRefTimeTol);
  EXPECT_NEAR(d.samples.back().t, 1551178681.9819, kRefTimeTol);
  for (std::size_t i = 1; i < d.samples.size(); ++i) {
    ASSERT_GT(d.samples[i].t, d.samples[i - 1].t) << i;
    ASSERT_EQ(d.samples[i].flags & kSampleSequenceGap, 0u) << i;
  }
  // The effective rate, 98.860 Hz.
  EXPECT_NEAR(double(d.samples.size() - 1) / (d.samples.back().t - d.samples.front().t), 98.860,
              0.001);
}

TEST(Cwa, Ax6SampleFileDecodesToItsReferenceValues) {
  std::unique_ptr<CwaReader> r;
  ReaderOptions keep;
  keep.keep_gyroscope = true;
  const Decoded d = readPath(kData + "/ggirread_ax6_testfile.cwa", keep, &r);
  ASSERT_EQ(d.samples.size(), 11320u);
  ASSERT_EQ(d.gyro.size(), 11320u);
  const RecordingInfo& info = r->info();
  EXPECT_EQ(info.device, "AX6");
  EXPECT_EQ(info.serial, "6011834");
  EXPECT_EQ(r->sessionId(), 993u);
  EXPECT_EQ(info.rate_hz, 100.0);
  EXPECT_EQ(info.range_g, 16.0);
  EXPECT_TRUE(info.has_gyroscope);
  EXPECT_NE(info.description.find("±250 °/s"), std::string::npos) << info.description;
  EXPECT_EQ(r->counts().damaged_blocks, 0u);
  EXPECT_EQ(r->counts().gaps, 0u);
  EXPECT_NEAR(r->counts().temperature_min, 27.05, 0.005);
  EXPECT_NEAR(r->counts().temperature_max, 28.22, 0.005);

  const double first[3][3] = {{0.007324, 0.071289, 0.008789},
                              {0.001953, 0.066406, 0.007812},
                              {0.007812, 0.068359, 0.001953}};
  const double gyro[3][3] = {
      {0.2747, -0.5035, 15.7700}, {0.2823, -0.4807, 15.7928}, {0.2747, -0.5035, 15.7700}};
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(d.samples[i].axes[a], first[i][a], 5e-7) << i << "," << a;
      EXPECT_NEAR(d.gyro[i][a], gyro[i][a], 5e-5) << i << "," << a;
    }
  // Exact at 2048 LSB/g.
  for (const Sample& s : d.samples)
    for (double v : s.axes) ASSERT_EQ(v * 2048, std::round(v * 2048));
  EXPECT_NEAR(meanNorm(d.samples), 1.53654, 5e-6);
  EXPECT_NEAR(d.samples.front().t, 1577135046.6958, kRefTimeTol);
  EXPECT_NEAR(d.samples.back().t, 1577135160.9856, kRefTimeTol);
  // 44 axis values at ±16 g: the samples holding them are flagged saturated.
  int at_range = 0;
  std::size_t flagged = 0;
  for (const Sample& s : d.samples) {
    int here = 0;
    for (double v : s.axes) here += std::fabs(v) >= 15.99 ? 1 : 0;
    at_range += here;
    if (here > 0) EXPECT_TRUE(s.saturated());
    flagged += s.saturated() ? 1 : 0;
  }
  EXPECT_EQ(at_range, 44);
  EXPECT_GT(flagged, 0u);

  // Without keep_gyroscope the same accelerometer, no gyroscope.
  const Decoded plain = readPath(kData + "/ggirread_ax6_testfile.cwa");
  EXPECT_TRUE(plain.gyro.empty());
  ASSERT_EQ(plain.samples.size(), d.samples.size());
  EXPECT_EQ(plain.samples[500].axes, d.samples[500].axes);
}

// skdh_ax6_sample.cwa sample for sample against scikit-digital-health's decoding.
TEST(Cwa, SkdhAx6MatchesItsReferenceDecodingSampleForSample) {
  std::unique_ptr<CwaReader> r;
  ReaderOptions keep;
  keep.keep_gyroscope = true;
  const Decoded d = readPath(kData + "/skdh_ax6_sample.cwa", keep, &r);
  ASSERT_EQ(d.samples.size(), 10360u);
  EXPECT_EQ(r->info().serial, "6011802");
  EXPECT_EQ(r->sessionId(), 0u);
  EXPECT_TRUE(r->info().metadata.empty());
  EXPECT_NEAR(r->counts().temperature_min, 25.88, 0.005);
  EXPECT_NEAR(r->counts().temperature_max, 28.52, 0.005);
  EXPECT_NEAR(meanNorm(d.samples), 1.04669, 5e-6);
  EXPECT_NEAR(d.samples.front().t, 1572339786.3015, kRefTimeTol);
  EXPECT_NEAR(d.samples.back().t, 1572339891.5692, kRefTimeTol);

  std::ifstream in(kData + "/skdh_ax6_sample.reference.csv");
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line, "time,ax,ay,az,gx,gy,gz,temperature");
  std::size_t i = 0;
  double worst_dt = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(i, d.samples.size());
    std::istringstream row(line);
    double v[8];
    char comma = 0;
    row >> v[0];
    for (int k = 1; k < 8; ++k) row >> comma >> v[k];
    ASSERT_TRUE(row) << line;
    const Sample& s = d.samples[i];
    for (int a = 0; a < 3; ++a) {
      // The reference has 6 decimals; the file's resolution is 1/2048 g and 2000/32768 °/s.
      ASSERT_EQ(std::lround(s.axes[a] * 2048), std::lround(v[1 + a] * 2048)) << i;
      ASSERT_NEAR(s.axes[a], v[1 + a], 5.001e-7) << i;
      ASSERT_EQ(std::lround(d.gyro[i][a] * 32768 / 2000), std::lround(v[4 + a] * 32768 / 2000))
          << i;
    }
    worst_dt = std::max(worst_dt, std::fabs(s.t - v[0]));
    // skdh's temperature is (raw − 171)/3.142; ours raw × 75/256 − 50: the same raw value.
    const int raw = int(std::lround((s.temperature + 50.0) * 256 / 75));
    ASSERT_NEAR(v[7], cwa::temperatureSkdh(raw), 1e-5) << i;
    ++i;
  }
  EXPECT_EQ(i, d.samples.size());
  EXPECT_LT(worst_dt, 0.020);
  std::printf("skdh_ax6_sample.cwa: largest time difference to skdh %.2f ms\n", worst_dt * 1e3);
}

// The other temperature formulas of formats.md §1.8, at the AX3 file's raw values: their
// offsets from ours, as docs/recordings.md quotes them.
TEST(Cwa, TemperatureFormulasOffsets) {
  EXPECT_NEAR(cwa::temperatureCelsius(258), 25.5859, 5e-5);
  EXPECT_NEAR(cwa::temperatureCelsius(261), 26.4648, 5e-5);
  EXPECT_NEAR(cwa::temperatureOmcalibrate(260) - cwa::temperatureCelsius(260), -7.67, 0.005);
  EXPECT_NEAR(cwa::temperatureSkdh(260) - cwa::temperatureCelsius(260), 2.15, 0.005);
  EXPECT_NEAR(cwa::temperatureCwaConvertSql(260) - cwa::temperatureCelsius(260), 1.02, 0.005);
}

// GGIRread's corrupt-block file gives exactly the clean file's samples minus its 6 damaged
// blocks (0, 13, 14, 142, 143, 144).
TEST(Cwa, CorruptBlockFileGivesTheCleanSamplesMinusTheDamagedBlocks) {
  const Decoded clean = readPath(kData + "/ggirread_ax3_testfile.cwa");
  std::unique_ptr<CwaReader> r;
  const Decoded bad =
      readPath(kData + "/ggirread_ax3_testfile_corrupt_blocks_0_13_14_142_143_144.cwa", {}, &r);
  const std::vector<std::uint64_t> damaged = {0, 13, 14, 142, 143, 144};
  const ReadCounts& c = r->counts();
  ASSERT_EQ(c.damaged_blocks, damaged.size());
  ASSERT_EQ(c.damaged.size(), damaged.size());
  for (std::size_t k = 0; k < damaged.size(); ++k) {
    EXPECT_EQ(c.damaged[k].index, damaged[k]);
    EXPECT_EQ(c.damaged[k].offset, 1024 + 512 * damaged[k]);
    EXPECT_NE(c.damaged[k].reason.find("checksum fails"), std::string::npos) << c.damaged[k].reason;
  }
  std::vector<Sample> expected;
  for (std::size_t i = 0; i < clean.samples.size(); ++i) {
    const std::uint64_t block = i / 120;
    if (std::find(damaged.begin(), damaged.end(), block) == damaged.end())
      expected.push_back(clean.samples[i]);
  }
  ASSERT_EQ(bad.samples.size(), 17400u - 6 * 120);
  ASSERT_EQ(bad.samples.size(), expected.size());
  double worst_dt = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(bad.samples[i].axes, expected[i].axes) << i;
    ASSERT_EQ(bad.samples[i].temperature, expected[i].temperature) << i;
    worst_dt = std::max(worst_dt, std::fabs(bad.samples[i].t - expected[i].t));
  }
  // Only the ends of segments are extrapolated instead of interpolated.
  EXPECT_LT(worst_dt, 0.002);
  std::printf("corrupt-block file: largest time difference to the clean file %.3f ms\n",
              worst_dt * 1e3);
  // One gap (blocks 13–14); blocks 0 and 142–144 are at the ends, with nothing to span.
  ASSERT_EQ(c.gaps, 1u);
  const std::size_t after = 12 * 120;  // the first sample of block 15 in the damaged file
  EXPECT_TRUE(bad.samples[after].afterGap());
  EXPECT_EQ(c.gap_list[0].t_start, bad.samples[after - 1].t);
  EXPECT_EQ(c.gap_list[0].t_end, bad.samples[after].t);
  EXPECT_NE(c.gap_list[0].reason.find("2 damaged blocks"), std::string::npos)
      << c.gap_list[0].reason;
  EXPECT_NEAR(c.gap_list[0].t_end - c.gap_list[0].t_start, 241 / 98.86, 0.01);
  for (std::size_t i = 0; i < bad.samples.size(); ++i)
    if (i != after) ASSERT_FALSE(bad.samples[i].afterGap()) << i;
}

// A sample stream like a device's: the real rate off the nominal one, a slow temperature.
std::vector<Sample> makeSamples(std::size_t n, double t0, double rate, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Sample> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    Sample& s = out[i];
    s.t = t0 + double(i) / rate;
    s.axes = {std::sin(double(i) * 0.01) + noise(rng), std::cos(double(i) * 0.013) + noise(rng),
              0.5 + noise(rng)};
    s.temperature = float(20.0 + 5.0 * double(i) / double(n));
  }
  return out;
}

std::string writeCwa(const std::string& name, const CwaWriterOptions& opt,
                     const std::vector<Sample>& samples,
                     const std::vector<std::array<float, 3>>& gyro = {}) {
  const std::string path = tempPath(name);
  auto w = CwaWriter::create(path, opt);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  if (!w.ok()) return path;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Status st = gyro.empty() ? (*w)->add(samples[i]) : (*w)->add(samples[i], gyro[i]);
    EXPECT_TRUE(st.ok()) << (st.ok() ? "" : st.error().message);
  }
  const Status st = (*w)->close();
  EXPECT_TRUE(st.ok()) << (st.ok() ? "" : st.error().message);
  return path;
}

// What the writer stores for a value in g: the file's resolution and range.
double quantised(double g, const CwaWriterOptions& opt, int e) {
  if (opt.packing == CwaWriterOptions::Packing::kPacked10) {
    const double q = std::clamp(std::round(g * 256.0 / double(1 << e)), -512.0, 511.0);
    return q * double(1 << e) / 256.0;
  }
  const double lsb =
      opt.device == CwaWriterOptions::Device::kAx6 ? 2048.0 * 16.0 / opt.range_g : 256.0;
  return std::clamp(std::round(g * lsb), -32768.0, 32767.0) / lsb;
}

struct RoundTripCase {
  const char* name;
  CwaWriterOptions::Device device;
  CwaWriterOptions::Packing packing;
  bool gyro;
  double rate_hz, range_g, real_rate_hz;
};

class CwaRoundTrip : public testing::TestWithParam<RoundTripCase> {};

TEST_P(CwaRoundTrip, WriterFilesReadBackAsWritten) {
  const RoundTripCase& tc = GetParam();
  CwaWriterOptions opt;
  opt.device = tc.device;
  opt.packing = tc.packing;
  opt.gyroscope = tc.gyro;
  opt.rate_hz = tc.rate_hz;
  opt.range_g = tc.range_g;
  opt.gyro_range_dps = 500;
  opt.device_id = 123456;
  opt.session_id = 77;
  opt.annotation = {{"_sc", "subject 7"}, {"_icocal", "{\"offset\":[0.01,-0.02,0.03]}&x=1"}};
  const std::size_t n = 2000 + 37;  // a partly full last block
  const double t0 = 1700000000.123;
  auto samples = makeSamples(n, t0, tc.real_rate_hz, 7);
  std::vector<std::array<float, 3>> gyro;
  if (tc.gyro)
    for (std::size_t i = 0; i < n; ++i)
      gyro.push_back({float(100 * std::sin(double(i) * 0.1)), -20.f, float(i % 400) - 200.f});
  const std::string path = writeCwa(std::string(tc.name) + ".cwa", opt, samples, gyro);

  std::unique_ptr<CwaReader> r;
  ReaderOptions ro;
  ro.keep_gyroscope = true;
  const Decoded d = readPath(path, ro, &r);
  ASSERT_EQ(d.samples.size(), n);
  EXPECT_EQ(r->info().serial, "123456");
  EXPECT_EQ(r->sessionId(), 77u);
  EXPECT_EQ(r->info().rate_hz, tc.rate_hz);
  EXPECT_EQ(r->info().range_g, tc.range_g);
  EXPECT_EQ(r->info().device, tc.device == CwaWriterOptions::Device::kAx6 ? "AX6" : "AX3");
  EXPECT_EQ(r->info().metadata, opt.annotation);
  EXPECT_EQ(r->counts().damaged_blocks, 0u);
  EXPECT_EQ(r->counts().gaps, 0u);
  EXPECT_EQ(d.gyro.size(), tc.gyro ? n : 0u);
  const int capacity =
      cwa::blockCapacity(tc.packing == CwaWriterOptions::Packing::kPacked10 ? cwa::kAx3Packed
                         : tc.gyro                                          ? cwa::kGyroAccelInt16
                                                                            : cwa::kAccelInt16);
  double worst_dt = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Sample& in = samples[i];
    const Sample& out = d.samples[i];
    int e = 0;
    if (tc.packing == CwaWriterOptions::Packing::kPacked10) {
      while (e < 3 && (std::fabs(std::round(in.axes[0] * 256 / (1 << e))) > 511 ||
                       std::fabs(std::round(in.axes[1] * 256 / (1 << e))) > 511 ||
                       std::fabs(std::round(in.axes[2] * 256 / (1 << e))) > 511))
        ++e;
    }
    for (int a = 0; a < 3; ++a)
      ASSERT_EQ(out.axes[a], quantised(in.axes[a], opt, e)) << i << " axis " << a;
    if (tc.gyro)
      for (int a = 0; a < 3; ++a)
        ASSERT_NEAR(d.gyro[i][a], gyro[i][a], 500.0 / 32768 / 2 + 1e-4) << i;
    // One temperature per block: its first sample's, at 75/256 °C resolution.
    const double block_t = samples[i - i % std::size_t(capacity)].temperature;
    ASSERT_NEAR(out.temperature, block_t, 75.0 / 256 / 2 + 1e-5) << i;
    worst_dt = std::max(worst_dt, std::fabs(out.t - in.t));
  }
  // Anchors hold 1/32768 s; interpolation adds nothing for evenly spaced samples.
  EXPECT_LT(worst_dt, 1.0 / 32768 + 1e-6) << tc.name;
}

using D = CwaWriterOptions::Device;
using P = CwaWriterOptions::Packing;
INSTANTIATE_TEST_SUITE_P(
    Layouts, CwaRoundTrip,
    testing::Values(
        RoundTripCase{"ax3_packed_100", D::kAx3, P::kPacked10, false, 100, 8, 98.86},
        RoundTripCase{"ax3_packed_12_5_16g", D::kAx3, P::kPacked10, false, 12.5, 16, 12.47},
        RoundTripCase{"ax3_packed_3200_2g", D::kAx3, P::kPacked10, false, 3200, 2, 3211},
        RoundTripCase{"ax3_int16_50", D::kAx3, P::kInt16, false, 50, 4, 50.2},
        RoundTripCase{"ax6_accel_200", D::kAx6, P::kInt16, false, 200, 8, 197.3},
        RoundTripCase{"ax6_gyro_100", D::kAx6, P::kInt16, true, 100, 16, 98.4},
        RoundTripCase{"ax6_gyro_800_2g", D::kAx6, P::kInt16, true, 800, 2, 801}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Cwa, WriterWithoutFractionGivesTimesToASample) {
  CwaWriterOptions opt;
  opt.fractional_time = false;
  const auto samples = makeSamples(1200, 1600000000.37, 100.0, 3);
  const Decoded d = readPath(writeCwa("nofrac.cwa", opt, samples));
  ASSERT_EQ(d.samples.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    ASSERT_NEAR(d.samples[i].t, samples[i].t, 0.011) << i;
}

TEST(Cwa, WriterRefusesWhatTheFormatCannotHold) {
  CwaWriterOptions opt;
  opt.rate_hz = 90;
  auto w = CwaWriter::create(tempPath("refuse.cwa"), opt);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("rate code"), std::string::npos) << w.error().message;
  opt = {};
  opt.device = D::kAx6;
  EXPECT_FALSE(CwaWriter::create(tempPath("refuse.cwa"), opt).ok());  // packed AX6
  opt = {};
  opt.gyroscope = true;
  EXPECT_FALSE(CwaWriter::create(tempPath("refuse.cwa"), opt).ok());  // AX3 gyro
  opt = {};
  auto ok = CwaWriter::create(tempPath("refuse.cwa"), opt);
  ASSERT_TRUE(ok.ok());
  Sample s;
  s.t = 946684799.0;  // 1999-12-31 23:59:59
  EXPECT_FALSE((*ok)->add(s).ok());
  s.t = 1e9;
  s.axes[1] = NAN;
  EXPECT_FALSE((*ok)->add(s).ok());
}

// A generated file with a missing block (sequence gap), a block whose checksum fails and a
// truncated tail: every other sample comes back as written, the damage counted and placed.
TEST(Cwa, GeneratedDamagedFile) {
  CwaWriterOptions opt;
  const std::size_t blocks = 50;
  const auto samples = makeSamples(blocks * 120, 1650000000.5, 99.2, 11);
  const std::string clean = writeCwa("damage_clean.cwa", opt, samples);
  auto bytes = slurp(clean);
  ASSERT_EQ(bytes.size(), 1024 + 512 * blocks);
  const auto at = [](std::size_t block) { return 1024 + 512 * block; };
  // Block 30: one byte of its samples changed, so its checksum fails.
  bytes[at(30) + 100] ^= 0x5A;
  // The tail: 23 whole samples of block 49 and half of the 24th.
  bytes.resize(at(49) + 30 + 4 * 23 + 2);
  // Block 20 taken out: the sequence jumps from 19 to 21.
  bytes.erase(bytes.begin() + std::ptrdiff_t(at(20)), bytes.begin() + std::ptrdiff_t(at(21)));
  const std::string path = tempPath("damaged.cwa");
  spill(path, bytes);

  std::unique_ptr<CwaReader> r;
  const Decoded d = readPath(path, {}, &r);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::size_t b = i / 120;
    if (b == 20 || b == 30 || (b == 49 && i % 120 >= 23)) continue;
    kept.push_back(i);
  }
  ASSERT_EQ(d.samples.size(), kept.size());
  ASSERT_EQ(d.samples.size(), 47 * 120 + 23);
  const Decoded whole = readPath(clean);
  ASSERT_EQ(whole.samples.size(), samples.size());
  for (std::size_t j = 0; j < kept.size(); ++j) {
    ASSERT_EQ(d.samples[j].axes, whole.samples[kept[j]].axes) << j;
    ASSERT_NEAR(d.samples[j].t, samples[kept[j]].t, 1e-4) << j;
  }
  const ReadCounts& c = r->counts();
  EXPECT_TRUE(c.truncated_tail);
  ASSERT_EQ(c.damaged_blocks, 1u);
  EXPECT_EQ(c.damaged[0].index, 29u);  // block 30 of the writer is the 30th on disk
  EXPECT_EQ(c.damaged[0].offset, at(29));
  EXPECT_NE(c.damaged[0].reason.find("checksum fails"), std::string::npos);
  ASSERT_EQ(c.gaps, 2u);
  EXPECT_NE(c.gap_list[0].reason.find("sequence jumps from 19 to 21"), std::string::npos)
      << c.gap_list[0].reason;
  EXPECT_NE(c.gap_list[1].reason.find("1 damaged block"), std::string::npos)
      << c.gap_list[1].reason;
  EXPECT_NEAR(c.gap_list[0].t_end - c.gap_list[0].t_start, 121 / 99.2, 1e-3);
  std::vector<std::size_t> flagged;
  for (std::size_t j = 0; j < d.samples.size(); ++j)
    if (d.samples[j].afterGap()) flagged.push_back(j);
  EXPECT_EQ(flagged, (std::vector<std::size_t>{20 * 120, 29 * 120}));
}

TEST(Cwa, RefusesFilesThatAreNotCwaWithAMessage) {
  auto missing = CwaReader::open(tempPath("does_not_exist.cwa"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("cannot open"), std::string::npos);

  spill(tempPath("text.cwa"), {'t', ',', 'x', '\n'});
  auto text = CwaReader::open(tempPath("text.cwa"));
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().message.find("not an Axivity .cwa file"), std::string::npos);

  auto header = slurp(kData + "/ggirread_ax3_testfile.cwa");
  header.resize(700);
  spill(tempPath("short_header.cwa"), header);
  auto cut = CwaReader::open(tempPath("short_header.cwa"));
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().message.find("cut short (700 of 1024 bytes)"), std::string::npos)
      << cut.error().message;

  // A header and nothing else: opens, no samples.
  header = slurp(kData + "/ggirread_ax3_testfile.cwa");
  header.resize(1024);
  spill(tempPath("header_only.cwa"), header);
  std::unique_ptr<CwaReader> r;
  const Decoded d = readPath(tempPath("header_only.cwa"), {}, &r);
  EXPECT_TRUE(d.samples.empty());
  EXPECT_EQ(r->info().rate_hz, 100.0);
  EXPECT_EQ(r->counts().damaged_blocks, 0u);
}

TEST(Cwa, GarbageBlocksAreCountedNeverACrash) {
  auto bytes = slurp(kData + "/ggirread_ax3_testfile.cwa");
  std::mt19937 rng(5);
  // Blocks 40–59 overwritten with random bytes; block 70 with "AX" and random bytes; block 80
  // erased (0xFF); a wrong session id in block 90 (checksum fixed up).
  for (std::size_t i = 1024 + 512 * 40; i < 1024 + 512 * 60; ++i) bytes[i] = std::uint8_t(rng());
  for (std::size_t i = 1024 + 512 * 70 + 2; i < 1024 + 512 * 71; ++i)
    bytes[i] = std::uint8_t(rng());
  std::fill(bytes.begin() + 1024 + 512 * 80, bytes.begin() + 1024 + 512 * 81, 0xFF);
  unsigned char* b90 = bytes.data() + 1024 + 512 * 90;
  cwa::writeU32(b90 + 6, 27);
  cwa::writeU16(b90 + 510, 0);
  cwa::writeU16(b90 + 510, std::uint16_t(0x10000u - cwa::blockWordSum(b90)));
  spill(tempPath("garbage.cwa"), bytes);
  std::unique_ptr<CwaReader> r;
  const Decoded d = readPath(tempPath("garbage.cwa"), {}, &r);
  EXPECT_EQ(d.samples.size(), (145u - 23u) * 120u);
  const ReadCounts& c = r->counts();
  EXPECT_EQ(c.damaged_blocks, 23u);
  EXPECT_EQ(c.gaps, 4u);  // 40–59, 70, 80, 90
  bool erased = false, session = false;
  for (const auto& b : c.damaged) {
    erased |= b.index == 80 && b.reason.find("erased") != std::string::npos;
    session |=
        b.index == 90 && b.reason.find("session id 27, not the header's 26") != std::string::npos;
  }
  EXPECT_TRUE(erased);
  EXPECT_TRUE(session);
  for (const Sample& s : d.samples) ASSERT_TRUE(s.finite());
}

TEST(Cwa, AnnotationDecoding) {
  const auto pairs = cwa::decodeAnnotation("_p=right+wrist&_x=a%26b%3Dc&flag&&_n=100%25  \xFF");
  ASSERT_EQ(pairs.size(), 4u);
  EXPECT_EQ(pairs[0].second, "right wrist");
  EXPECT_EQ(pairs[1].second, "a&b=c");
  EXPECT_EQ(pairs[2], std::make_pair(std::string("flag"), std::string()));
  EXPECT_EQ(pairs[3].second, "100%");
  EXPECT_EQ(cwa::decodeAnnotation(cwa::encodeAnnotation(pairs)), pairs);
}

TEST(Cwa, PackedTimeRoundTrips) {
  // 2019-02-26 10:55:07 as stored in ggirread_ax3_testfile.cwa block 0.
  EXPECT_EQ(cwa::unpackTime(0x4CB4ADC7), 1551178507);
  EXPECT_EQ(cwa::packTime(1551178507), 0x4CB4ADC7u);
  for (std::int64_t t : {946684800LL, 951782400LL, 1709164800LL, 2000000000LL, 2966371199LL})
    EXPECT_EQ(cwa::unpackTime(*cwa::packTime(t)), t) << t;
  EXPECT_FALSE(cwa::packTime(946684799).has_value());
  EXPECT_FALSE(cwa::packTime(2966371200).has_value());
  EXPECT_FALSE(cwa::unpackTime(0).has_value());  // month 0
}

}  // namespace
}  // namespace icocal
