// Report parser (driven by the reference profile) and serial line parsing/splitting.
#include <gtest/gtest.h>

#include <vector>

#include "device/line_parser.hpp"
#include "device/profile.hpp"
#include "device/reference_protocol.hpp"
#include "device/report_parser.hpp"

namespace icocal {
namespace {

DeviceProfile referenceHid() {
  auto p = loadProfile(std::string(ICOCAL_PROFILE_DIR_FOR_TESTS) + "/icocal-mu-imu-hid.json");
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.value();
}

// 10-bit counts at 256 counts/g, ±2 g: −512..511.
InputUnits tenBitUnits() {
  InputUnits u;
  u.sensitivity = 256.0;
  u.range_g = 2.0;
  return u;
}

TEST(ReportParser, DecodesFramesTemperatureAndUniformTimes) {
  const DeviceProfile profile = referenceHid();
  ReportParser parser(profile.report, 100.0, tenBitUnits());
  std::vector<reference::Frame> frames = {{1, -2, 256}, {-300, 511, -512}, {7, 8, 9}};
  auto report = reference::encodeReport(40, frames, 2345);
  std::vector<Sample> out(parser.maxFrames());
  ReportOutcome r = parser.parse(report, 10.0, out.data());
  ASSERT_FALSE(r.malformed) << r.reason;
  ASSERT_EQ(r.frames, 3u);
  EXPECT_EQ(r.lost, 0u);
  EXPECT_EQ(out[0].axes, (std::array<double, 3>{1, -2, 256}));
  EXPECT_EQ(out[1].axes, (std::array<double, 3>{-300, 511, -512}));
  EXPECT_FLOAT_EQ(out[0].temperature, 23.45f);
  EXPECT_FALSE(out[0].saturated());
  EXPECT_TRUE(out[1].saturated());
  EXPECT_DOUBLE_EQ(out[0].t, 10.0);
  EXPECT_DOUBLE_EQ(out[2].t, 10.02);
  // Next report continues the sequence: no loss, times continue.
  auto next = reference::encodeReport(43, frames, reference::kNoTemperature);
  r = parser.parse(next, 10.5, out.data());
  EXPECT_EQ(r.lost, 0u);
  EXPECT_DOUBLE_EQ(out[0].t, 10.03);
  EXPECT_FALSE(out[0].hasTemperature());
  EXPECT_FALSE(out[0].afterGap());
}

TEST(ReportParser, CountsSequenceGapsAcrossTheWrap) {
  ReportParser parser(referenceHid().report, 100.0);
  std::vector<reference::Frame> two = {{1, 1, 1}, {2, 2, 2}};
  std::vector<Sample> out(9);
  ASSERT_EQ(parser.parse(reference::encodeReport(65534, two, 0), 0.0, out.data()).lost, 0u);
  // 65534 + 2 = 0 expected; 5 arrives: 5 frames lost, wrapped.
  ReportOutcome r = parser.parse(reference::encodeReport(5, two, 0), 0.1, out.data());
  EXPECT_EQ(r.lost, 5u);
  EXPECT_TRUE(out[0].afterGap());
  EXPECT_FALSE(out[1].afterGap());
  EXPECT_DOUBLE_EQ(out[0].t, 0.07);  // frame index 2 + 5 lost
  // A jump back (device restarted) is not counted as a loss.
  r = parser.parse(reference::encodeReport(1, two, 0), 0.2, out.data());
  EXPECT_EQ(r.lost, 0u);
}

TEST(ReportParser, RefusesMalformedReports) {
  const DeviceProfile profile = referenceHid();
  ReportParser parser(profile.report, 100.0);
  std::vector<Sample> out(9);
  std::vector<reference::Frame> one = {{1, 2, 3}};
  auto good = reference::encodeReport(0, one, 0);
  auto wrong_id = good;
  wrong_id[0] = 0x07;
  EXPECT_TRUE(parser.parse(wrong_id, 0, out.data()).malformed);
  EXPECT_TRUE(parser.parse(std::span(good).first(3), 0, out.data()).malformed);
  auto zero_frames = good;
  zero_frames[4] = 0;
  EXPECT_TRUE(parser.parse(zero_frames, 0, out.data()).malformed);
  auto ten_frames = good;
  ten_frames[4] = 10;
  EXPECT_TRUE(parser.parse(ten_frames, 0, out.data()).malformed);
  // Cut inside the frames: 3 frames need 8 + 18 bytes.
  auto three = good;
  three[4] = 3;
  EXPECT_TRUE(parser.parse(std::span(three).first(20), 0, out.data()).malformed);
  EXPECT_FALSE(parser.parse(std::span(three).first(26), 0, out.data()).malformed);
}

TEST(ReportParser, AppliesAxisOrderSignsAndBigEndian) {
  ReportLayout layout;
  layout.length = 7;
  layout.report_id = -1;
  layout.frames_offset = 1;
  layout.frame_stride = 6;
  for (int i = 0; i < 3; ++i) {
    layout.axes[static_cast<std::size_t>(i)] = ReportField{2 * i, FieldType::Int16, true};
  }
  layout.axis_order = {1, 0, 2};
  layout.axis_sign = {1, -1, 1};
  ReportParser parser(layout, 50.0);
  const std::uint8_t bytes[7] = {0xaa, 0x00, 0x10, 0xff, 0xfe, 0x01, 0x00};  // 16, -2, 256
  Sample s[1];
  ReportOutcome r = parser.parse(bytes, 1.0, s);
  ASSERT_FALSE(r.malformed);
  EXPECT_EQ(s[0].axes, (std::array<double, 3>{-2, -16, 256}));
  EXPECT_DOUBLE_EQ(s[0].t, 1.0);
}

TEST(LineParser, MotionCalRawTakesTheFirstThreeIntegers) {
  LineOutcome o = parseLine("Raw:-120,8000,310,1,2,3,-400,500,600\r", LineFormat::Auto);
  ASSERT_EQ(o.kind, LineKind::Sample);
  EXPECT_EQ(o.sample.axes, (std::array<double, 3>{-120, 8000, 310}));
  EXPECT_FALSE(o.has_time);
  EXPECT_EQ(parseLine("Raw:1,2", LineFormat::Auto).kind, LineKind::Malformed);
  EXPECT_EQ(parseLine("Raw:1,2.5,3", LineFormat::Auto).kind, LineKind::Malformed);
  EXPECT_EQ(parseLine("Raw:1,,3", LineFormat::Auto).kind, LineKind::Malformed);
  EXPECT_EQ(parseLine("Raw:1,x,3", LineFormat::Raw).kind, LineKind::Malformed);
  EXPECT_EQ(parseLine("Uni:0.1,0.2,9.8,0,0,0,1,2,3", LineFormat::Auto).kind, LineKind::Ignored);
  EXPECT_EQ(parseLine("Cal1:0,0,0", LineFormat::Auto).kind, LineKind::Ignored);
  EXPECT_EQ(parseLine("1,2,3", LineFormat::Raw).kind, LineKind::Malformed);
}

TEST(LineParser, RawFieldsFollowTheSeparatorRules) {
  // Accepted: commas with blanks around them, runs of blanks, semicolons, a leading '+',
  // blanks before and after the payload, up to 12 fields.
  for (const char* good : {"Raw:1,2,3", "Raw: 1 , 2 ,3 ", "Raw:1 2\t3", "Raw:1;2;3", "Raw:+1,2,+3",
                           "  Raw:1,2,3\r", "Raw:1,2,3,4,5,6,7,8,9,10,11,12", "Raw:-0,0,-9"}) {
    const LineOutcome o = parseLine(good, LineFormat::Auto);
    EXPECT_EQ(o.kind, LineKind::Sample) << good;
  }
  EXPECT_EQ(parseLine("Raw: 1 , -2 ,3 ", LineFormat::Raw).sample.axes,
            (std::array<double, 3>{1, -2, 3}));
  // Refused: empty fields, trailing separators, too many fields, anything but an integer.
  for (const char* bad :
       {"Raw:", "Raw: ", "Raw:,1,2,3", "Raw:1,2,3,", "Raw:1,2,3, ", "Raw:1,,2,3", "Raw:1;;2;3",
        "Raw:1,2,3,4,5,6,7,8,9,10,11,12,13", "Raw:1,2,3x", "Raw:1,2,0x3", "Raw:1,2,-", "Raw:1,2,+",
        "Raw:1,2,3.0", "Raw:1,2,1e3", "Raw:1,2,99999999999999999999", "Raw:1,2,\xff", "Raw:1,2,3 ,",
        "Raw:1 ,, 2, 3"}) {
    EXPECT_EQ(parseLine(bad, LineFormat::Auto).kind, LineKind::Malformed) << bad;
  }
}

TEST(LineParser, PlainXyzAndTxyzLines) {
  LineOutcome xyz = parseLine("0.01, -0.02, 0.998", LineFormat::Auto);
  ASSERT_EQ(xyz.kind, LineKind::Sample);
  EXPECT_FALSE(xyz.has_time);
  EXPECT_DOUBLE_EQ(xyz.sample.axes[2], 0.998);
  LineOutcome t = parseLine("1500 12 -3 255", LineFormat::Auto, 0.001);
  ASSERT_EQ(t.kind, LineKind::Sample);
  EXPECT_TRUE(t.has_time);
  EXPECT_DOUBLE_EQ(t.sample.t, 1.5);
  EXPECT_EQ(t.sample.axes, (std::array<double, 3>{12, -3, 255}));
  LineOutcome temp = parseLine("0.5,1,2,3,24.5", LineFormat::Txyz);
  ASSERT_EQ(temp.kind, LineKind::Sample);
  EXPECT_FLOAT_EQ(temp.sample.temperature, 24.5f);
  EXPECT_EQ(parseLine("t,x,y,z", LineFormat::Auto).kind, LineKind::Ignored);
  EXPECT_EQ(parseLine("# comment", LineFormat::Auto).kind, LineKind::Ignored);
  EXPECT_EQ(parseLine("   ", LineFormat::Auto).kind, LineKind::Ignored);
  for (const char* bad : {"1,2", "1,2,3,4,5,6", "1,2,nan", "1,2,inf", "1,2,3,", ",1,2,3", "1;;2;3",
                          "hello world 3", "1e999,2,3", "\x01\x02\xff", "1,2,3x"}) {
    EXPECT_EQ(parseLine(bad, LineFormat::Auto).kind, LineKind::Malformed) << bad;
  }
  EXPECT_EQ(parseLine("1,2,3,4", LineFormat::Xyz).kind, LineKind::Malformed);
  EXPECT_EQ(parseLine("1,2,3", LineFormat::Txyz).kind, LineKind::Malformed);
}

TEST(LineSplitter, JoinsSplitLinesAndCutsOverlongOnes) {
  LineSplitter split;
  std::string_view line;
  bool overlong = false;
  split.feed("Raw:1,2,");
  EXPECT_FALSE(split.next(line, overlong));
  split.feed("3,4,5,6,7,8,9\r\nRaw:4");
  ASSERT_TRUE(split.next(line, overlong));
  EXPECT_EQ(line, "Raw:1,2,3,4,5,6,7,8,9\r");
  EXPECT_FALSE(overlong);
  EXPECT_FALSE(split.next(line, overlong));
  split.feed(",5,6\n");
  ASSERT_TRUE(split.next(line, overlong));
  EXPECT_EQ(line, "Raw:4,5,6");
  // An endless line without '\n' is reported once as overlong, then skipped to its end.
  split.feed(std::string(LineSplitter::kMaxLine + 10, 'x'));
  ASSERT_TRUE(split.next(line, overlong));
  EXPECT_TRUE(overlong);
  split.feed(std::string(3000, 'y'));
  EXPECT_FALSE(split.next(line, overlong));
  split.feed("yyy\n1,2,3\n");
  ASSERT_TRUE(split.next(line, overlong));
  EXPECT_FALSE(overlong);
  EXPECT_EQ(line, "1,2,3");
  EXPECT_FALSE(split.next(line, overlong));
}

}  // namespace
}  // namespace icocal
