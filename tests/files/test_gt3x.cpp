// The ActiGraph .gt3x reader on GGIR's sample file (formats.md §4) and on damaged and generated
// files written here with libzip.
#include <gtest/gtest.h>
#include <zip.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/files/gt3x_reader.hpp"

namespace icocal {
namespace {

namespace fs = std::filesystem;
const std::string kDir = ICOCAL_TEST_DATA_DIR;
const std::string kGgir = kDir + "/ggir_actigraph_testfile.gt3x";
constexpr double kLocal0 = 1598436540.0;  // 2020-08-26 10:09:00, the first record's time
constexpr int kTz = 7200;                 // TimeZone: 02:00:00

std::vector<unsigned char> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// The entries of a ZIP archive, read with libzip.
std::vector<unsigned char> entry(const std::string& zip_path, const char* name) {
  int err = 0;
  zip_t* za = zip_open(zip_path.c_str(), ZIP_RDONLY, &err);
  EXPECT_NE(za, nullptr);
  std::vector<unsigned char> out;
  if (!za) return out;
  zip_stat_t st;
  if (zip_stat(za, name, 0, &st) == 0) {
    out.resize(st.size);
    zip_file_t* f = zip_fopen(za, name, 0);
    EXPECT_EQ(zip_fread(f, out.data(), out.size()), zip_int64_t(out.size()));
    zip_fclose(f);
  }
  zip_discard(za);
  return out;
}

// Writes a ZIP archive holding `entries` (name, bytes), deflated or stored.
void writeZip(const std::string& path,
              const std::vector<std::pair<std::string, std::vector<unsigned char>>>& entries,
              bool deflate = false) {
  fs::remove(path);
  int err = 0;
  zip_t* za = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(za, nullptr);
  for (auto& [name, bytes] : entries) {
    zip_source_t* src = zip_source_buffer(za, bytes.data(), bytes.size(), 0);
    ASSERT_NE(src, nullptr);
    zip_int64_t idx = zip_file_add(za, name.c_str(), src, ZIP_FL_OVERWRITE);
    ASSERT_GE(idx, 0);
    zip_set_file_compression(za, zip_uint64_t(idx), deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
  }
  ASSERT_EQ(zip_close(za), 0);
}

struct Decoded {
  std::unique_ptr<Gt3xReader> reader;
  std::vector<Sample> samples;
};

Decoded decode(const std::string& path) {
  Decoded d;
  auto r = Gt3xReader::open(path);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (!r.ok()) return d;
  d.reader = std::move(r.value());
  std::vector<Sample> block;
  while (d.reader->readBlock(block)) d.samples.insert(d.samples.end(), block.begin(), block.end());
  return d;
}

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("icocal_gt3x_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// One log.bin record: separator, type, time, size, payload, checksum.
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

std::vector<unsigned char> text(const std::string& s) {
  return {s.begin(), s.end()};
}

TEST(Gt3x, GgirSampleFileDecodesToItsReferenceValues) {
  Decoded d = decode(kGgir);
  ASSERT_TRUE(d.reader);
  const RecordingInfo& info = d.reader->info();
  EXPECT_EQ(info.format, RecordingFormat::kGt3x);
  EXPECT_EQ(info.serial, "MOS2E39180594");
  EXPECT_EQ(info.device, "wGT3XBT");
  EXPECT_EQ(info.firmware, "1.9.2");
  EXPECT_DOUBLE_EQ(info.rate_hz, 30.0);
  EXPECT_DOUBLE_EQ(info.range_g, 8.0);
  EXPECT_TRUE(info.axes_in_g);
  EXPECT_TRUE(info.unix_time);
  ASSERT_TRUE(info.utc_offset_s.has_value());
  EXPECT_EQ(*info.utc_offset_s, kTz);
  EXPECT_DOUBLE_EQ(d.reader->accelScale(), 256.0);  // PARAMETERS ACCEL_SCALE 0x09400000
  EXPECT_TRUE(d.reader->idleSleepEnabled());        // FEATURE_ENABLE 0x184
  EXPECT_FALSE(d.reader->nhanes());
  EXPECT_EQ(d.reader->usbMarkers(), 1u);
  // info.txt's decimal comma ("Battery Voltage: 4,03") is kept as written in the metadata.
  bool battery = false;
  for (auto& [k, v] : info.metadata) battery |= k == "Battery Voltage" && v == "4,03";
  EXPECT_TRUE(battery);

  const ReadCounts& c = d.reader->counts();
  ASSERT_EQ(d.samples.size(), 17640u);  // 588 records × 30, not 53040 (gaps are not filled)
  EXPECT_EQ(c.samples, 17640u);
  EXPECT_EQ(c.damaged_blocks, 0u);
  EXPECT_FALSE(c.truncated_tail);
  EXPECT_TRUE(std::isnan(c.temperature_min));

  // First three samples, as integer counts (Y, X, Z packed; shown X, Y, Z).
  const int first[3][3] = {{1, 6, -245}, {-3, -1, -244}, {-3, -3, -244}};
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_EQ(d.samples[i].axes[a] * 256.0, first[i][a]) << i << a;
  EXPECT_NEAR(d.samples[0].axes[2], -0.957031, 5e-7);

  // Local wall clock 10:09:00 at +02:00 is 08:09:00 UTC; the last sample 10:38:27 + 29/30.
  EXPECT_DOUBLE_EQ(d.samples.front().t, kLocal0 - kTz);
  EXPECT_NEAR(d.samples.back().t, kLocal0 + 1767.0 + 29.0 / 30.0 - kTz, 1e-6);

  double mean = 0, sum3 = 0;
  for (const Sample& s : d.samples) {
    mean += std::sqrt(s.axes[0] * s.axes[0] + s.axes[1] * s.axes[1] + s.axes[2] * s.axes[2]);
    for (double v : s.axes) sum3 += std::round(v * 1000.0) / 1000.0;  // half away from zero
  }
  EXPECT_NEAR(mean / d.samples.size(), 1.01201, 5e-6);
  EXPECT_NEAR(sum3, 2732.35, 0.005);  // GGIR's test_greadaccfile.R
}

TEST(Gt3x, IdleSleepGapsAreGapsNotRepeatedSamples) {
  Decoded d = decode(kGgir);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(c.gaps, 23u);
  ASSERT_EQ(c.gap_list.size(), 23u);
  double missing = 0;
  for (const TimeGap& g : c.gap_list) {
    EXPECT_EQ(g.reason, "idle sleep");
    EXPECT_GT(g.t_end - g.t_start, 1.0);
    missing += g.t_end - g.t_start - 1.0 / 30.0;
  }
  EXPECT_NEAR(missing, 1180.0, 1e-6);  // formats.md §4: 1180 of 1768 s
  // Outside the 23 flagged samples the step is exactly one sample period, and no sample
  // repeats its predecessor's time (a forward fill would give 35400 more samples).
  int flagged = 0, gaps_seen = 0;
  for (std::size_t i = 1; i < d.samples.size(); ++i) {
    const double dt = d.samples[i].t - d.samples[i - 1].t;
    if (d.samples[i].afterGap()) {
      ++flagged;
      EXPECT_NEAR(d.samples[i].t, c.gap_list[gaps_seen].t_end, 1e-9);
      EXPECT_NEAR(d.samples[i - 1].t, c.gap_list[gaps_seen].t_start, 1e-9);
      ++gaps_seen;
    } else {
      EXPECT_NEAR(dt, 1.0 / 30.0, 1e-6) << i;
    }
  }
  EXPECT_EQ(flagged, 23);
  EXPECT_FALSE(d.samples.front().afterGap());
}

TEST(Gt3x, ABadChecksumRecordIsSkippedCountedAndResynchronised) {
  std::vector<unsigned char> log = entry(kGgir, "log.bin");
  std::vector<unsigned char> info = entry(kGgir, "info.txt");
  ASSERT_EQ(log.size(), 87732u);
  ASSERT_EQ(log[1228], 0x1E);  // the second ACTIVITY record (10:09:01)
  log[1228 + 8 + 40] ^= 0x10;  // one bit of its payload
  const std::string path = tmp("badsum.gt3x");
  writeZip(path, {{"info.txt", info}, {"log.bin", log}});
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(c.damaged_blocks, 1u);
  ASSERT_EQ(c.damaged.size(), 1u);
  EXPECT_EQ(c.damaged[0].offset, 1228u);
  EXPECT_NE(c.damaged[0].reason.find("checksum fails"), std::string::npos) << c.damaged[0].reason;
  EXPECT_EQ(d.samples.size(), 17640u - 30u);
  // The lost second is a gap of its own, before the 23 idle-sleep ones.
  EXPECT_EQ(c.gaps, 24u);
  EXPECT_EQ(c.gap_list[0].reason, "damaged record");
  EXPECT_NEAR(c.gap_list[0].t_end, kLocal0 + 2 - kTz, 1e-9);
  EXPECT_TRUE(d.samples[30].afterGap());
  EXPECT_DOUBLE_EQ(d.samples[30].t, kLocal0 + 2 - kTz);
  fs::remove(path);
}

TEST(Gt3x, ADamagedSizeFieldNearTheEndDoesNotEndTheFile) {
  std::vector<unsigned char> log = entry(kGgir, "log.bin");
  std::vector<unsigned char> info = entry(kGgir, "info.txt");
  ASSERT_EQ(log[87408], 0x1E);  // the last-but-one ACTIVITY record (10:38:26)
  log[87408 + 6] = 0xFF;        // its size: 135 -> 4095, past the end of log.bin
  log[87408 + 7] = 0x0F;
  const std::string path = tmp("size.gt3x");
  writeZip(path, {{"info.txt", info}, {"log.bin", log}});
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(d.samples.size(), 17640u - 30u);  // the record after it is still read
  ASSERT_EQ(c.damaged_blocks, 1u);
  EXPECT_EQ(c.damaged[0].offset, 87408u);
  EXPECT_NE(c.damaged[0].reason.find("runs past the end"), std::string::npos);
  EXPECT_FALSE(c.truncated_tail);
  EXPECT_EQ(c.gaps, 24u);
  EXPECT_NEAR(d.samples.back().t, kLocal0 + 1767.0 + 29.0 / 30.0 - kTz, 1e-6);
  fs::remove(path);
}

TEST(Gt3x, JunkBetweenRecordsIsOneDamagedBlockZeroPaddingIsNone) {
  std::vector<unsigned char> log = entry(kGgir, "log.bin");
  std::vector<unsigned char> info = entry(kGgir, "info.txt");
  // Zero bytes after the first ACTIVITY record (documented padding), then junk with a false
  // separator (0x1E) in it after the second.
  const std::vector<unsigned char> zeros(5, 0);
  const std::vector<unsigned char> junk = {0x55, 0x1E, 0x00, 0x01, 0x02, 0x03, 0x04, 0xFF, 0x00};
  std::vector<unsigned char> edited(log.begin(), log.begin() + 1217);
  edited.insert(edited.end(), zeros.begin(), zeros.end());
  edited.insert(edited.end(), log.begin() + 1217, log.begin() + 1372);
  const std::size_t junk_at = edited.size();
  edited.insert(edited.end(), junk.begin(), junk.end());
  edited.insert(edited.end(), log.begin() + 1372, log.end());
  const std::string path = tmp("junk.gt3x");
  writeZip(path, {{"info.txt", info}, {"log.bin", edited}}, true);
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(d.samples.size(), 17640u);  // nothing lost
  EXPECT_EQ(c.damaged_blocks, 1u);
  ASSERT_EQ(c.damaged.size(), 1u);
  EXPECT_EQ(c.damaged[0].offset, junk_at);
  EXPECT_EQ(c.gaps, 23u);
  fs::remove(path);
}

TEST(Gt3x, ATruncatedLogBinGivesTheWholeSamplesOfItsLastRecord) {
  std::vector<unsigned char> log = entry(kGgir, "log.bin");
  std::vector<unsigned char> info = entry(kGgir, "info.txt");
  // Cut inside the second ACTIVITY record's payload, 70 of its 135 bytes present.
  log.resize(1228 + 8 + 70);
  const std::string path = tmp("cut.gt3x");
  writeZip(path, {{"info.txt", info}, {"log.bin", log}}, true);
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_TRUE(c.truncated_tail);
  EXPECT_EQ(c.damaged_blocks, 0u);
  ASSERT_EQ(d.samples.size(), 30u + 15u);  // 70 bytes hold ⌊560/36⌋ = 15 samples
  EXPECT_DOUBLE_EQ(d.samples[30].t, kLocal0 + 1 - kTz);
  EXPECT_NEAR(d.samples[44].t, kLocal0 + 1 + 14.0 / 30.0 - kTz, 1e-9);
  fs::remove(path);
}

TEST(Gt3x, ACutShortFileOrAZipWithoutLogBinIsRefusedWithAMessage) {
  // The copy of a .gt3x cut in half: its ZIP directory (at the end) is gone.
  std::vector<unsigned char> bytes = slurp(kGgir);
  const std::string half = tmp("half.gt3x");
  {
    std::ofstream f(half, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size() / 2));
  }
  auto r = Gt3xReader::open(half);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(half), std::string::npos);
  EXPECT_NE(r.error().message.find("copy the file again"), std::string::npos) << r.error().message;

  const std::string other = tmp("other.gt3x");
  writeZip(other, {{"readme.txt", text("hello")}});
  auto r2 = Gt3xReader::open(other);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("neither log.bin nor activity.bin"), std::string::npos);

  auto r3 = Gt3xReader::open(tmp("missing.gt3x"));
  ASSERT_FALSE(r3.ok());
  EXPECT_NE(r3.error().message.find("cannot open"), std::string::npos) << r3.error().message;
  fs::remove(half);
  fs::remove(other);
}

TEST(Gt3x, ADamagedStoredEntryFailsItsCrcAndSaysSo) {
  // A byte flipped in the archive itself (log.bin is stored): the record's checksum catches it
  // and libzip's CRC-32 of the entry fails at its end; both are reported, nothing crashes.
  std::vector<unsigned char> bytes = slurp(kGgir);
  const std::vector<unsigned char> log = entry(kGgir, "log.bin");
  // Find log.bin's data in the archive: the first 64 bytes of the entry.
  auto at = std::search(bytes.begin(), bytes.end(), log.begin(), log.begin() + 64);
  ASSERT_NE(at, bytes.end());
  const std::size_t data = std::size_t(at - bytes.begin());
  bytes[data + 1228 + 8 + 40] ^= 0x10;
  const std::string path = tmp("crc.gt3x");
  {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(d.samples.size(), 17640u - 30u);
  ASSERT_EQ(c.damaged_blocks, 2u);
  EXPECT_NE(c.damaged[0].reason.find("checksum fails"), std::string::npos);
  EXPECT_NE(c.damaged[1].reason.find("cannot be read past"), std::string::npos)
      << c.damaged[1].reason;
  EXPECT_TRUE(c.truncated_tail);
  fs::remove(path);
}

// A generated file: PARAMETERS with a scale of 341 (float encoding), ACTIVITY2 records with
// known int16 values, a USB marker, a UsedUtc LocalTimeLog and a TimeZone that must then be
// ignored; a record whose time runs back.
TEST(Gt3x, Activity2ScaleParameterAndUsedUtcOnAGeneratedFile) {
  const std::uint32_t t0 = 1700000000;
  std::vector<unsigned char> log;
  auto add = [&](const std::vector<unsigned char>& r) {
    log.insert(log.end(), r.begin(), r.end());
  };
  add(record(0x06, t0, text(R"({"MetadataType":"LocalTimeLog","UsedUtc":true})")));
  // ACCEL_SCALE 341 = 0.666015625 * 2^9: fraction 0.666015625 * 2^23 = 0x553FFF..; pick an
  // exact value instead: 341 = 341/512 * 2^9, fraction = 341 * 2^14 = 0x554000.
  std::vector<unsigned char> params = {0x00, 0x00, 55, 0x00, 0x00, 0x40, 0x55, 0x09,   // scale
                                       0x01, 0x00, 10, 0x00, 4,    0x00, 0x00, 0x00};  // 4 Hz
  add(record(0x15, t0, params));
  auto a2 = [&](std::uint32_t ts, int base) {
    std::vector<unsigned char> p;
    for (int i = 0; i < 4; ++i)
      for (int v : {base + i, -(base + i), 341 * (i - 2)}) {
        const auto u = static_cast<std::uint16_t>(std::int16_t(v));
        p.push_back(u & 0xFF);
        p.push_back(u >> 8);
      }
    return record(0x1A, ts, p);
  };
  add(a2(t0 + 1, 100));
  add(a2(t0 + 2, 200));
  add(record(0x1A, t0 + 3, {0x5A}));  // USB marker
  add(a2(t0 + 6, 300));
  add(a2(t0 + 5, 400));  // runs back: skipped and counted
  add(a2(t0 + 7, 500));
  const std::string path = tmp("act2.gt3x");
  writeZip(path,
           {{"info.txt", text("\xEF\xBB\xBFSerial Number: TAS1H30182785\r\nSample Rate: "
                              "4\r\nTimeZone: -05:00:00\r\n")},
            {"log.bin", log}},
           true);
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  EXPECT_EQ(d.reader->info().device, "GT9X Link");  // from the serial
  EXPECT_DOUBLE_EQ(d.reader->accelScale(), 341.0);
  EXPECT_FALSE(d.reader->info().utc_offset_s.has_value());  // UsedUtc: times are UTC
  ASSERT_EQ(d.samples.size(), 16u);
  EXPECT_DOUBLE_EQ(d.samples[0].t, t0 + 1.0);
  EXPECT_DOUBLE_EQ(d.samples[3].t, t0 + 1.75);
  EXPECT_DOUBLE_EQ(d.samples[0].axes[0] * 341.0, 100.0);
  EXPECT_DOUBLE_EQ(d.samples[0].axes[1] * 341.0, -100.0);
  EXPECT_DOUBLE_EQ(d.samples[0].axes[2], -2.0);
  EXPECT_DOUBLE_EQ(d.samples[7].axes[0] * 341.0, 203.0);
  const ReadCounts& c = d.reader->counts();
  EXPECT_EQ(d.reader->usbMarkers(), 1u);
  EXPECT_EQ(c.gaps, 1u);
  ASSERT_EQ(c.gap_list.size(), 1u);
  EXPECT_EQ(c.gap_list[0].reason, "USB connection");
  EXPECT_TRUE(d.samples[8].afterGap());
  EXPECT_DOUBLE_EQ(d.samples[8].t, t0 + 6.0);
  EXPECT_EQ(c.damaged_blocks, 1u);
  ASSERT_EQ(c.damaged.size(), 1u);
  EXPECT_NE(c.damaged[0].reason.find("does not move forward"), std::string::npos);
  EXPECT_DOUBLE_EQ(d.samples[12].t, t0 + 7.0);
  EXPECT_DOUBLE_EQ(d.samples[12].axes[0] * 341.0, 500.0);
  fs::remove(path);
}

// The NHANES layout: activity.bin, one 12-bit Y, X, Z stream at 341 LSB/g from Start Date.
TEST(Gt3x, NhanesActivityBinOnAGeneratedFile) {
  // Samples (x, y, z) = (k, -k, 2047 - k) for k = 0..6; packed as Y, X, Z, 36 bits each.
  std::vector<int> values;
  for (int k = 0; k < 7; ++k) {
    values.push_back(-k);                         // Y
    values.push_back(k);                          // X
    values.push_back(k == 6 ? -2048 : 2047 - k);  // Z
  }
  std::vector<unsigned char> bin;
  unsigned acc = 0;
  int bits = 0;
  for (int v : values) {
    acc = (acc << 12) | (unsigned(v) & 0xFFF);
    bits += 12;
    while (bits >= 8) {
      bin.push_back((acc >> (bits - 8)) & 0xFF);
      bits -= 8;
    }
  }
  if (bits > 0) bin.push_back((acc << (8 - bits)) & 0xFF);  // 7 samples = 31.5 bytes → 32
  ASSERT_EQ(bin.size(), 32u);
  // Start Date 2012-01-01 00:00:00 local in .NET ticks; TimeZone -05:00.
  const long long ticks = 621355968000000000LL + 1325376000LL * 10000000LL;
  const std::string info =
      "Serial Number: NEO1C12345678\nSample Rate: 80\nStart Date: " + std::to_string(ticks) +
      "\nTimeZone: -05:00:00\n";
  const std::string path = tmp("neo.gt3x");
  writeZip(path, {{"info.txt", text(info)}, {"activity.bin", bin}}, true);
  Decoded d = decode(path);
  ASSERT_TRUE(d.reader);
  EXPECT_TRUE(d.reader->nhanes());
  EXPECT_EQ(d.reader->info().device, "GT3X+");
  EXPECT_DOUBLE_EQ(d.reader->accelScale(), 341.0);
  ASSERT_EQ(d.samples.size(), 7u);
  for (int k = 0; k < 7; ++k) {
    EXPECT_DOUBLE_EQ(d.samples[k].axes[0] * 341.0, k);
    EXPECT_DOUBLE_EQ(d.samples[k].axes[1] * 341.0, -k);
    EXPECT_DOUBLE_EQ(d.samples[k].axes[2] * 341.0, k == 6 ? -2048 : 2047 - k);
    EXPECT_DOUBLE_EQ(d.samples[k].t, 1325376000.0 + 5 * 3600 + k / 80.0);
  }
  EXPECT_TRUE(d.samples[6].saturated());
  EXPECT_FALSE(d.samples[0].afterGap());
  fs::remove(path);
}

}  // namespace
}  // namespace icocal
