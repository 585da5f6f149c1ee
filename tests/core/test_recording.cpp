// RecordingReader on real files on disk: every accepted layout, malformed rows, truncation,
// CRLF, empty files, binary garbage and files larger than the read buffer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/files/recording.hpp"

namespace icocal {
namespace {

// Writes text to a fresh file under the test temp dir and returns its path.
std::string writeFile(const std::string& name, const std::string& contents) {
  const std::string path = testing::TempDir() + "icocal_recording_" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(contents.data(), std::streamsize(contents.size()));
  EXPECT_TRUE(out.good()) << path;
  return path;
}

std::vector<Sample> readAll(RecordingReader& r) {
  std::vector<Sample> out;
  Sample s;
  while (r.next(s)) out.push_back(s);
  return out;
}

TEST(Recording, HeaderWithExtraColumnsAndTemperature) {
  const auto path = writeFile("header.csv",
                              "t,x,y,z,note,temperature\n"
                              "0.00,12,-3,256,a,21.5\n"
                              "0.01,13,-2,255,b,21.75\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->layout().has_header);
  EXPECT_EQ(r->layout().delimiter, ',');
  EXPECT_EQ(r->layout().temperature_column, 5);
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[1].t, 0.01);
  EXPECT_EQ(s[1].axes[0], 13.0);
  EXPECT_EQ(s[1].axes[1], -2.0);
  EXPECT_EQ(s[1].axes[2], 255.0);
  EXPECT_FLOAT_EQ(s[0].temperature, 21.5f);
  EXPECT_EQ(r->malformedCount(), 0u);
  EXPECT_EQ(r->samplesRead(), 2u);
  EXPECT_EQ(r->line(), 3u);
}

TEST(Recording, ColumnsInAnyOrderWithUnitsAndSpaces) {
  const auto path = writeFile("order.csv",
                              "\"Z [counts]\" , Y, X , Time (s), Temp\n"
                              " 3 , 2 , 1 , 0.5 ,  \n"
                              "+6,5,4,+1e0,nan\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u) << (r->malformedRows().empty() ? "" : r->malformedRows()[0].reason);
  EXPECT_EQ(s[0].axes, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(s[0].t, 0.5);
  EXPECT_FALSE(s[0].hasTemperature());  // empty temperature: unknown
  EXPECT_EQ(s[1].axes, (std::array<double, 3>{4, 5, 6}));
  EXPECT_EQ(s[1].t, 1.0);
  EXPECT_FALSE(s[1].hasTemperature());  // "nan" temperature: unknown, not malformed
}

TEST(Recording, ImuTkStyleWhitespaceWithoutHeader) {
  const auto path = writeFile("imutk.txt",
                              "   1.3420000000e+03   -1.2e-01\t 9.81e+00  3.0e-2\n"
                              "1.3430000000e+03 -1.1e-01 9.80e+00 3.1e-2 999\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->layout().has_header);
  EXPECT_EQ(r->layout().delimiter, ' ');
  EXPECT_EQ(r->layout().time_column, 0);
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t, 1342.0);
  EXPECT_EQ(s[0].axes[0], -0.12);
  EXPECT_EQ(s[0].axes[1], 9.81);
  EXPECT_EQ(s[0].axes[2], 0.03);
  EXPECT_EQ(s[1].axes[2], 0.031);  // the fifth column is ignored
  EXPECT_EQ(s[0].flags, 0u);
}

TEST(Recording, HeaderXYZWithoutTimeUsesRowIndex) {
  const auto path = writeFile("xyz.csv",
                              "x,y,z\n"
                              "1,2,3\n"
                              "# a comment does not count as a row\n"
                              "4,5\n"
                              "7,8,9\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->layout().time_column, -1);
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t, 0.0);
  EXPECT_EQ(s[1].t, 2.0);  // the malformed row 1 leaves a gap
  ASSERT_EQ(r->malformedCount(), 1u);
  EXPECT_EQ(r->malformedRows()[0].line, 4u);
  EXPECT_NE(r->malformedRows()[0].reason.find("found 2"), std::string::npos);
}

TEST(Recording, ThreeNumbersWithoutHeaderAreXYZ) {
  const auto path = writeFile("xyz.txt", "10 20 30\n11 21 31\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t, 0.0);
  EXPECT_EQ(s[1].t, 1.0);
  EXPECT_EQ(s[1].axes[2], 31.0);
}

TEST(Recording, CommentsBlankLinesCrlfAndByteOrderMark) {
  const auto path = writeFile("crlf.csv",
                              "\xEF\xBB\xBF# recorded by a test\r\n"
                              "\r\n"
                              "   # indented comment\r\n"
                              "t,x,y,z\r\n"
                              "0,1,2,3\r\n"
                              "\r\n"
                              "1,4,5,6\r\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->layout().column_names.back(), "z");  // no '\r' left in the name
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].axes[2], 6.0);
  EXPECT_EQ(r->malformedCount(), 0u);
  EXPECT_EQ(r->line(), 7u);
}

TEST(Recording, ByteOrderMarkBeforeHeaderlessData) {
  const auto path = writeFile("bom.txt",
                              "\xEF\xBB\xBF"
                              "0 1 2 3\n1 4 5 6\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].axes[0], 1.0);
  EXPECT_EQ(r->bytesRead(), r->totalBytes());
}

TEST(Recording, MalformedRowsAreCountedWithLinesAndReadingGoesOn) {
  const auto path = writeFile("bad.csv",
                              "t,x,y,z\n"
                              "0,1,2,3\n"      // 2 ok
                              "1,1,two,3\n"    // 3 not a number
                              "2,1,nan,3\n"    // 4 NaN
                              "3,inf,2,3\n"    // 5 Inf
                              "4,1,,3\n"       // 6 empty
                              "5,1,2\n"        // 7 too few
                              "6,1,2,3x\n"     // 8 trailing junk
                              "7,1e999,2,3\n"  // 9 overflow to Inf
                              "8,1,2,3\n");    // 10 ok
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].t, 8.0);
  ASSERT_EQ(r->malformedCount(), 7u);
  const auto& m = r->malformedRows();
  ASSERT_EQ(m.size(), 7u);
  const std::size_t lines[] = {3, 4, 5, 6, 7, 8, 9};
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(m[i].line, lines[i]) << m[i].reason;
  EXPECT_NE(m[0].reason.find("'y' is not a number: \"two\""), std::string::npos) << m[0].reason;
  EXPECT_NE(m[1].reason.find("not a finite number"), std::string::npos) << m[1].reason;
  EXPECT_NE(m[2].reason.find("'x'"), std::string::npos) << m[2].reason;
  EXPECT_NE(m[3].reason.find("empty"), std::string::npos) << m[3].reason;
  EXPECT_NE(m[4].reason.find("found 3"), std::string::npos) << m[4].reason;
  EXPECT_NE(m[6].reason.find("not a finite number"), std::string::npos) << m[6].reason;
  for (const auto& x : s) EXPECT_TRUE(x.finite());
}

TEST(Recording, KeepsTheFirstFewMalformedRowsButCountsAll) {
  std::string text = "t,x,y,z\n";
  for (int i = 0; i < 50; ++i) text += "oops\n0,1,2,3\n";
  auto r = RecordingReader::open(writeFile("many_bad.csv", text));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(readAll(*r).size(), 50u);
  EXPECT_EQ(r->malformedCount(), 50u);
  ASSERT_EQ(r->malformedRows().size(), RecordingReader::kKeptMalformedRows);
  EXPECT_EQ(r->malformedRows()[0].line, 2u);
  EXPECT_EQ(r->malformedRows()[1].line, 4u);
}

TEST(Recording, TruncatedLastLineIsMalformed) {
  const auto path = writeFile("truncated.csv", "t,x,y,z,temp\n0,1,2,3,20\n1,4,5");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(readAll(*r).size(), 1u);
  EXPECT_TRUE(r->lastLineUnterminated());
  ASSERT_EQ(r->malformedCount(), 1u);
  EXPECT_EQ(r->malformedRows()[0].line, 3u);
}

TEST(Recording, LastLineMissingOnlyTheOptionalColumnsIsCutShort) {
  // The row has t, x, y, z but not the note the header promises, and no line end.
  auto r = RecordingReader::open(writeFile("cut.csv", "t,x,y,z,note\n0,1,2,3,a\n1,4,5,6"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(readAll(*r).size(), 1u);
  ASSERT_EQ(r->malformedCount(), 1u);
  EXPECT_NE(r->malformedRows()[0].reason.find("cut short"), std::string::npos);
}

TEST(Recording, CompleteLastLineWithoutLineEndIsRead) {
  auto r = RecordingReader::open(writeFile("noeol.csv", "t,x,y,z\n0,1,2,3\n1,4,5,6"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].axes[2], 6.0);
  EXPECT_TRUE(r->lastLineUnterminated());
  EXPECT_EQ(r->bytesRead(), r->totalBytes());
}

TEST(Recording, EmptyAndCommentOnlyFilesAreRefused) {
  for (const char* text : {"", "\n\n", "# only a comment\n#another\n", "   \r\n"}) {
    const auto path = writeFile("empty.csv", text);
    auto r = RecordingReader::open(path);
    ASSERT_FALSE(r.ok()) << '"' << text << '"';
    EXPECT_NE(r.error().message.find(path), std::string::npos);
    EXPECT_NE(r.error().message.find("empty"), std::string::npos) << r.error().message;
  }
}

TEST(Recording, HeaderOnlyGivesNoSamples) {
  auto r = RecordingReader::open(writeFile("header_only.csv", "t,x,y,z\n"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  Sample s;
  EXPECT_FALSE(r->next(s));
  EXPECT_FALSE(r->next(s));  // stays at the end
  EXPECT_EQ(r->samplesRead(), 0u);
  EXPECT_FALSE(r->readError().has_value());
}

TEST(Recording, MissingFileAndDirectoryAreRefused) {
  auto r = RecordingReader::open(testing::TempDir() + "no/such/file.csv");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no/such/file.csv"), std::string::npos);
  auto d = RecordingReader::open(testing::TempDir());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("directory"), std::string::npos);
}

TEST(Recording, HeaderWithoutAxesIsRefusedWithTheColumnsFound) {
  auto r = RecordingReader::open(writeFile("noaxes.csv", "time,gx,gy,gz\n0,1,2,3\n"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("\"gx\""), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("line 1"), std::string::npos) << r.error().message;
  auto d = RecordingReader::open(writeFile("dup.csv", "t,x,ax,y,z\n"));
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("both give x"), std::string::npos) << d.error().message;
  auto two = RecordingReader::open(writeFile("two.txt", "1 2\n3 4\n"));
  ASSERT_FALSE(two.ok());
  EXPECT_NE(two.error().message.find("has 2 numbers"), std::string::npos);
}

TEST(Recording, BinaryGarbageNeverCrashesAndNeverGivesNonFiniteSamples) {
  std::mt19937_64 rng(42);
  for (int round = 0; round < 40; ++round) {
    std::string bytes(std::size_t(rng() % 5000), '\0');
    for (auto& c : bytes) c = char(rng());
    // Half the rounds behind a valid header, so the garbage reaches the row parser.
    if (round % 2) bytes = "t,x,y,z\n" + bytes;
    auto r = RecordingReader::open(writeFile("garbage.bin", bytes));
    if (!r.ok()) {
      EXPECT_FALSE(r.error().message.empty());
      continue;
    }
    Sample s;
    while (r->next(s)) EXPECT_TRUE(s.finite());
    EXPECT_LE(r->malformedRows().size(), RecordingReader::kKeptMalformedRows);
    for (const auto& m : r->malformedRows())
      for (char c : m.reason) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << int(c);
    EXPECT_EQ(r->bytesRead(), r->totalBytes());
  }
}

TEST(Recording, OverlongLineIsSkippedAsMalformed) {
  std::string text = "t,x,y,z\n0,1,2,3\n";
  text += std::string(RecordingReader::kBufferBytes + 12345, '7');
  text += "\n1,4,5,6\n";
  auto r = RecordingReader::open(writeFile("overlong.csv", text));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].axes[2], 6.0);
  ASSERT_EQ(r->malformedCount(), 1u);
  EXPECT_EQ(r->malformedRows()[0].line, 3u);
  EXPECT_EQ(r->line(), 4u);
}

TEST(Recording, FlagsColumn) {
  auto r = RecordingReader::open(
      writeFile("flags.csv", "t,x,y,z,flags\n0,1,2,3,1\n1,1,2,3,2\n2,1,2,3,-1\n"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = readAll(*r);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_TRUE(s[0].saturated());
  EXPECT_TRUE(s[1].afterGap());
  EXPECT_EQ(r->malformedCount(), 1u);
}

TEST(Recording, LargeFileAcrossBufferBoundariesIsExactAndReportsProgress) {
  // About 10 MiB: many buffer refills, lines split across them, every value round-tripped.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 300.0);
  std::vector<std::array<double, 4>> rows;
  std::string text = "t,x,y,z\n";
  char line[128];
  for (int i = 0; i < 200000; ++i) {
    const std::array<double, 4> v{i * 0.01, noise(rng), noise(rng), noise(rng)};
    rows.push_back(v);
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", v[0], v[1], v[2], v[3]);
    text += line;
  }
  const auto path = writeFile("large.csv", text);
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->totalBytes(), text.size());
  Sample s;
  std::size_t i = 0;
  std::uint64_t last_progress = 0;
  bool progress_moved_midway = false;
  while (r->next(s)) {
    ASSERT_LT(i, rows.size());
    ASSERT_EQ(s.t, rows[i][0]) << i;
    ASSERT_EQ(s.axes[0], rows[i][1]) << i;
    ASSERT_EQ(s.axes[1], rows[i][2]) << i;
    ASSERT_EQ(s.axes[2], rows[i][3]) << i;
    ASSERT_GE(r->bytesRead(), last_progress);
    if (r->bytesRead() > 0 && r->bytesRead() < r->totalBytes()) progress_moved_midway = true;
    last_progress = r->bytesRead();
    ++i;
  }
  EXPECT_EQ(i, rows.size());
  EXPECT_TRUE(progress_moved_midway);
  EXPECT_EQ(r->bytesRead(), r->totalBytes());
  EXPECT_EQ(r->malformedCount(), 0u);
}

TEST(Recording, ReaderMovesWithItsState) {
  auto r = RecordingReader::open(writeFile("move.csv", "t,x,y,z\n0,1,2,3\n1,4,5,6\n"));
  ASSERT_TRUE(r.ok());
  Sample s;
  ASSERT_TRUE(r->next(s));
  RecordingReader moved = std::move(r).value();
  ASSERT_TRUE(moved.next(s));
  EXPECT_EQ(s.axes[0], 4.0);
  EXPECT_FALSE(moved.next(s));
}

TEST(Recording, FacadeReportsInfoAndCountsOfTheCsvReader) {
  const auto path =
      writeFile("facade.csv", "t,x,y,z,temp\n0,1,2,3,20.5\n0.01,4,5,6,21.25\nbad\n0.02,7,8,9,\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_NE(r->csv(), nullptr);
  EXPECT_EQ(r->info().format, RecordingFormat::kCsv);
  EXPECT_TRUE(r->info().has_temperature);
  EXPECT_NE(r->describe().find("header t,x,y,z,temp"), std::string::npos) << r->describe();
  const auto all = readAll(*r);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(r->counts().samples, 3u);
  EXPECT_EQ(r->counts().damaged_blocks, 1u);  // the malformed row
  ASSERT_EQ(r->counts().damaged.size(), 1u);
  EXPECT_EQ(r->counts().damaged[0].index, 3u);  // line 4, 0-based
  EXPECT_EQ(r->counts().damaged[0].offset,
            std::string("t,x,y,z,temp\n0,1,2,3,20.5\n0.01,4,5,6,21.25\n").size());
  EXPECT_FLOAT_EQ(r->counts().temperature_min, 20.5f);
  EXPECT_FLOAT_EQ(r->counts().temperature_max, 21.25f);
  EXPECT_EQ(r->counts().bytes_read, r->counts().total_bytes);
}

TEST(Recording, LineNumbersFollowEachSampleAcrossBlocks) {
  // More rows than one block, with a comment and a malformed row inside the second block.
  std::string text = "t,x,y,z\n";
  const std::size_t rows = CsvReader::kBlockSamples + 100;
  for (std::size_t i = 0; i < rows; ++i) {
    if (i == CsvReader::kBlockSamples + 10) text += "# a comment\nnot,a,row,here\n";
    text += std::to_string(i) + ",1,2,3\n";
  }
  auto r = RecordingReader::open(writeFile("blocks.csv", text));
  ASSERT_TRUE(r.ok()) << r.error().message;
  Sample s;
  std::size_t i = 0;
  while (r->next(s)) {
    ASSERT_EQ(s.t, double(i));
    const std::size_t expected_line = i + 2 + (i >= CsvReader::kBlockSamples + 10 ? 2 : 0);
    ASSERT_EQ(r->line(), expected_line) << i;
    ++i;
  }
  EXPECT_EQ(i, rows);
  EXPECT_EQ(r->malformedCount(), 1u);
}

TEST(Recording, ContentNotNameChoosesTheReader) {
  // A .cwa header ("MD", packet length 1020) cut short after 8 bytes, under a .csv name: the
  // content decides (the .cwa reader refuses it), and the refusal names the file.
  const std::string bytes("MD\xFC\x03\x00\x00\x00\x00", 8);
  const auto path = writeFile("looks_like.csv", bytes);
  auto r = RecordingReader::open(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().message.find("x, y and z"), std::string::npos) << r.error().message;
}

TEST(Recording, NoTimeColumnTakesTheRate) {
  const auto path = writeFile("xyz_rate.csv", "x,y,z\n1,2,3\n4,5,6\nbad\n7,8,9\n");
  ReaderOptions options;
  options.rate_hz = 100.0;
  auto r = RecordingReader::open(path, options);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_DOUBLE_EQ(r->layout().row_rate_hz, 100.0);
  EXPECT_NE(r->describe().find("t = row / 100 Hz (--rate)"), std::string::npos) << r->describe();
  const auto all = readAll(*r);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_DOUBLE_EQ(all[1].t, 0.01);
  EXPECT_DOUBLE_EQ(all[2].t, 0.03);  // the malformed row keeps its place in time

  auto plain = RecordingReader::open(writeFile("xyz.csv", "x,y,z\n1,2,3\n4,5,6\n"));
  ASSERT_TRUE(plain.ok());
  EXPECT_NE(plain->describe().find("give --rate HZ"), std::string::npos) << plain->describe();
}

TEST(Recording, TimeUnitsFromTheNameTheValuesOrTheOption) {
  struct Case {
    const char* name;
    std::string text;
    TimeUnit option;
    double second_t;  // expected t of the second row, s
    const char* note;
  };
  const Case cases[] = {
      {"named_ms.csv", "t_ms,x,y,z\n0,1,2,3\n10,1,2,3\n20,1,2,3\n", TimeUnit::kAuto, 0.01,
       "t in ms (column name)"},
      {"bracket_us.csv", "time [us],x,y,z\n0,1,2,3\n10000,1,2,3\n", TimeUnit::kAuto, 0.01,
       "t in us (column name)"},
      {"steps_ms.csv", "t,x,y,z\n0,1,2,3\n10,1,2,3\n20,1,2,3\n30,1,2,3\n", TimeUnit::kAuto, 0.01,
       "t in ms (detected"},
      {"steps_ns.txt", "0 1 2 3\n10000000 1 2 3\n20000000 1 2 3\n", TimeUnit::kAuto, 0.01,
       "t in ns (detected"},
      {"unix_ms.csv", "t,x,y,z\n1700000000000,1,2,3\n1700000000010,1,2,3\n1700000000020,1,2,3\n",
       TimeUnit::kAuto, 1700000000.01, "Unix time in ms"},
      {"seconds.csv", "t,x,y,z\n0,1,2,3\n0.01,1,2,3\n0.02,1,2,3\n", TimeUnit::kAuto, 0.01,
       "t in s"},
      {"forced.csv", "t,x,y,z\n0,1,2,3\n10,1,2,3\n20,1,2,3\n", TimeUnit::kSeconds, 10.0,
       "t in s (--time-unit)"},
  };
  for (const Case& c : cases) {
    ReaderOptions options;
    options.time_unit = c.option;
    auto r = RecordingReader::open(writeFile(c.name, c.text), options);
    ASSERT_TRUE(r.ok()) << c.name << ": " << r.error().message;
    EXPECT_NE(r->describe().find(c.note), std::string::npos) << c.name << ": " << r->describe();
    const auto all = readAll(*r);
    ASSERT_GE(all.size(), 2u) << c.name;
    EXPECT_NEAR(all[1].t, c.second_t, 1e-9 * std::max(1.0, c.second_t)) << c.name;
  }
}

TEST(Recording, HeaderCommentsGiveTheUnitsAndFlagsAreRead) {
  const auto path = writeFile("own.csv",
                              "# icocal recording\n"
                              "# device: icocal reference μ-IMU\n"
                              "# serial: SN0001\n"
                              "# units: counts (t in s, temp in degC)\n"
                              "# sensitivity_per_g: 8192\n"
                              "# zero: 1,-2,3\n"
                              "# range_g: 4\n"
                              "# rate_hz: 200\n"
                              "t,x,y,z,temp,flags\n"
                              "0.000000,12,-256,8192,24.500,0\n"
                              "0.005000,32767,-256,8192,nan,3\n");
  auto r = RecordingReader::open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->info().units.sensitivity, 8192.0);
  EXPECT_EQ(r->info().units.zero, Vec3(1, -2, 3));
  EXPECT_EQ(r->info().units.range_g, 4.0);
  EXPECT_EQ(r->info().rate_hz, 200.0);
  EXPECT_EQ(r->info().device, "icocal reference μ-IMU");
  EXPECT_EQ(r->info().serial, "SN0001");
  const auto all = readAll(*r);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].flags, 0u);
  EXPECT_EQ(all[1].flags, kSampleSaturated | kSampleSequenceGap);
  EXPECT_EQ(r->counts().gaps, 1u);
  // Without the header, the units stay the neutral ones.
  auto bare = RecordingReader::open(writeFile("bare.csv", "t,x,y,z\n0,1,2,3\n"));
  ASSERT_TRUE(bare.ok());
  EXPECT_EQ(bare->info().units.sensitivity, 1.0);
  EXPECT_TRUE(std::isinf(bare->info().units.range_g));
}

TEST(Recording, SemicolonsAreSeparatorsAndDecimalCommasAreRefused) {
  auto semi = RecordingReader::open(writeFile("semi.csv", "t;x;y;z\n0;1.5;2;3\n0.01;4;5;6\n"));
  ASSERT_TRUE(semi.ok()) << semi.error().message;
  EXPECT_EQ(semi->layout().delimiter, ';');
  const auto all = readAll(*semi);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].axes[0], 1.5);
  EXPECT_EQ(all[1].t, 0.01);

  const std::pair<const char*, const char*> refused[] = {
      {"issue.csv", "1;2,5;3\n"},
      {"semi_header.csv", "t;x;y;z\n0;1,25;2;3\n"},
      {"tabs.tsv", "0\t1,25\t2\t3\n"},
      {"spaces.txt", "0 1,25 2 3\n"},
  };
  for (const auto& [name, text] : refused) {
    auto r = RecordingReader::open(writeFile(name, text));
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_NE(r.error().message.find("decimal comma"), std::string::npos)
        << name << ": " << r.error().message;
    EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  }
  // Comma-separated values with spaces after the commas are not decimal commas.
  auto spaced = RecordingReader::open(writeFile("spaced.csv", "0, 1, 2, 3\n1, 4, 5, 6\n"));
  ASSERT_TRUE(spaced.ok()) << spaced.error().message;
  EXPECT_EQ(readAll(*spaced).size(), 2u);
}

}  // namespace
}  // namespace icocal
