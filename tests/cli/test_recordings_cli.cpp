// `icocal calibrate`, `inspect` and `convert` as processes on real recordings: short holds, files
// without a time column or with other time units, separators and decimal commas (issue 11), and
// the inspect/convert contracts (issue 12).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/capture/simulator.hpp"
#include "tests/support/cli_test.hpp"

namespace icocal {
namespace {

using test_support::CliTest;
using test_support::ProcessResult;
using test_support::slurp;

// How a row of the simulated tour is written.
using RowWriter = std::function<void(std::FILE*, const Sample&)>;

class RecordingsCli : public CliTest {
 protected:
  // A 12-hold tour of a simulated ADXL345 (100 Hz, 4 mg noise, counts of 1/256 g, a true
  // calibration drawn from its datasheet ranges), holds of hold_s seconds, 1.5 s moves.
  std::string writeTour(const std::string& name, double hold_s, const std::string& header,
                        const RowWriter& row, std::uint64_t seed = 7) {
    TourOptions options;
    options.hold_s = hold_s;
    options.move_s = 1.5;
    options.rate_hz = 100.0;
    options.seed = seed;
    SimulatedTour tour(SimulatedSensor::adxl345(seed), options);
    const std::string p = path(name);
    std::FILE* f = std::fopen(p.c_str(), "wb");
    EXPECT_NE(f, nullptr);
    std::fputs(header.c_str(), f);
    Sample s;
    while (tour.next(s)) row(f, s);
    std::fclose(f);
    return p;
  }

  static void secondsRow(std::FILE* f, const Sample& s) {
    std::fprintf(f, "%.3f,%.0f,%.0f,%.0f\n", s.t, s.axes[0], s.axes[1], s.axes[2]);
  }

  // `calibrate --json`, parsed; the process result beside it.
  nlohmann::json calibrateJson(const std::string& args, ProcessResult* result = nullptr) {
    ProcessResult r = icocal("calibrate --json " + args);
    if (result) *result = r;
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception&) {
      ADD_FAILURE() << "not JSON: " << r.out << r.err;
      return {};
    }
  }
};

// Issue 11 item 1: 2.5 s holds gave 1 still window with the live capture's 2 s hold.
TEST_F(RecordingsCli, ShortHoldsAreFoundWithTheRecordingDefault) {
  const std::string in = writeTour("short.csv", 2.5, "t,x,y,z\n", secondsRow);
  ProcessResult r;
  const auto j = calibrateJson("--scale 256 --input " + in, &r);
  EXPECT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_EQ(j.value("windows", 0), 12) << r.out;
  // --hold still decides: 3 s is more than these holds give.
  const auto longer = calibrateJson("--scale 256 --hold 3 --input " + in);
  EXPECT_LT(longer.value("windows", 0), 12);
  // The text report says which hold it used.
  const ProcessResult text = icocal("calibrate --scale 256 --input " + in);
  EXPECT_NE(text.out.find("held ≥ 1.0 s): 12"), std::string::npos) << text.out;
  // And the gravity it used, saying once that the output is in units of local g.
  const std::size_t first = text.out.find("units of local g");
  ASSERT_NE(first, std::string::npos) << text.out;
  EXPECT_EQ(text.out.find("units of local g", first + 1), std::string::npos) << text.out;
}

// Issue 10: the model has no temperature term, so a session whose poses span more than 2 °C
// gets a warning, in the text and in --json (and its span either way).
TEST_F(RecordingsCli, CalibrateWarnsWhenThePosesSpanMoreThanTwoDegrees) {
  const auto warmingBy = [](double c_per_s) {
    return [c_per_s](std::FILE* f, const Sample& s) {
      std::fprintf(f, "%.3f,%.0f,%.0f,%.0f,%.2f\n", s.t, s.axes[0], s.axes[1], s.axes[2],
                   20.0 + c_per_s * s.t);
    };
  };
  // 54 s of tour: 0.06 °C/s spans about 3 °C over the holds, 0.02 °C/s about 1 °C.
  const std::string warm = writeTour("warm.csv", 3.0, "t,x,y,z,temperature\n", warmingBy(0.06));
  const std::string steady = writeTour("steady.csv", 3.0, "t,x,y,z,temperature\n", warmingBy(0.02));
  ProcessResult r;
  auto j = calibrateJson("--scale 256 --input " + warm, &r);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const double span = j["temperature_span_c"].get<double>();
  EXPECT_GT(span, 2.5);
  EXPECT_LT(span, 3.3);
  const auto& reasons = j["verdict"]["reasons"];
  ASSERT_FALSE(reasons.empty());
  const std::string last = reasons.back().get<std::string>();
  EXPECT_NE(last.find("Warning: the temperature changed by "), std::string::npos) << last;
  EXPECT_NE(last.find("(more than 2.0 °C)"), std::string::npos) << last;
  const ProcessResult text = icocal("calibrate --scale 256 --input " + warm);
  EXPECT_NE(text.out.find("Temperature span: "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("Warning: the temperature changed by"), std::string::npos) << text.out;
  j = calibrateJson("--scale 256 --input " + steady, &r);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_LT(j["temperature_span_c"].get<double>(), 1.2);
  for (const auto& reason : j["verdict"]["reasons"])
    EXPECT_EQ(reason.get<std::string>().find("temperature changed"), std::string::npos) << reason;
}

// Issue 10: a recording of a profiled device carries the profile's per-pose model error
// (`# pose_error_mg:`, written by `stream --record`); calibrate's verdict uses it unless
// --pose-error says otherwise, and says which.
TEST_F(RecordingsCli, CalibrateTakesThePoseErrorFromTheRecordingUnlessGiven) {
  const std::string profiled =
      writeTour("profiled.csv", 3.0, "# pose_error_mg: 3.5\nt,x,y,z\n", secondsRow);
  const std::string plain = writeTour("plain.csv", 3.0, "t,x,y,z\n", secondsRow);
  ProcessResult r;
  auto j = calibrateJson("--scale 256 --input " + profiled, &r);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_DOUBLE_EQ(j["pose_error_mg"].get<double>(), 3.5);
  EXPECT_EQ(j["pose_error_source"], "the sensor profile's, from the recording");
  const auto profiled_se = j["stderr"][6].get<double>();
  j = calibrateJson("--scale 256 --pose-error 1 --input " + profiled, &r);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_DOUBLE_EQ(j["pose_error_mg"].get<double>(), 1.0);
  EXPECT_EQ(j["pose_error_source"], "given (--pose-error)");
  // The same poses weighted with 1 mg instead of 3.5 mg of model error: smaller SEs.
  EXPECT_LT(j["stderr"][6].get<double>(), profiled_se);
  j = calibrateJson("--scale 256 --input " + plain, &r);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_DOUBLE_EQ(j["pose_error_mg"].get<double>(), 2.0);
  EXPECT_EQ(j["pose_error_source"], "default for a MEMS part");
  const ProcessResult text = icocal("calibrate --scale 256 --input " + profiled);
  EXPECT_NE(text.out.find("Per-pose model error: 3.5 mg (the sensor profile's"), std::string::npos)
      << text.out;
}

// Issue 11 item 2: x,y,z only; the rate makes the time.
TEST_F(RecordingsCli, XyzFileCalibratesWithItsRate) {
  const std::string in = writeTour("xyz.csv", 3.0, "x,y,z\n", [](std::FILE* f, const Sample& s) {
    std::fprintf(f, "%.0f,%.0f,%.0f\n", s.axes[0], s.axes[1], s.axes[2]);
  });
  const ProcessResult refused = icocal("calibrate --scale 256 --input " + in);
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.err.find("no time column"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--rate"), std::string::npos) << refused.err;

  ProcessResult r;
  const auto j = calibrateJson("--scale 256 --rate 100 --input " + in, &r);
  EXPECT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_EQ(j.value("windows", 0), 12) << r.out;
  const ProcessResult text = icocal("calibrate --scale 256 --rate 100 --input " + in);
  EXPECT_NE(text.out.find("t = row / 100 Hz (--rate)"), std::string::npos) << text.out;
}

// Issue 11 item 2: time in ms, µs or ns is detected (and said), or taken from --time-unit.
TEST_F(RecordingsCli, TimeInMillisecondsMicrosecondsOrNanoseconds) {
  const std::string ms = writeTour("ms.csv", 3.0, "t,x,y,z\n", [](std::FILE* f, const Sample& s) {
    std::fprintf(f, "%.0f,%.0f,%.0f,%.0f\n", s.t * 1e3, s.axes[0], s.axes[1], s.axes[2]);
  });
  const std::string ns = writeTour("ns.txt", 3.0, "", [](std::FILE* f, const Sample& s) {
    std::fprintf(f, "%.0f %.0f %.0f %.0f\n", 1.7e18 + s.t * 1e9, s.axes[0], s.axes[1], s.axes[2]);
  });
  const std::string us =
      writeTour("us.csv", 3.0, "time_us,x,y,z\n", [](std::FILE* f, const Sample& s) {
        std::fprintf(f, "%.0f,%.0f,%.0f,%.0f\n", s.t * 1e6, s.axes[0], s.axes[1], s.axes[2]);
      });
  for (const auto& [file, note] : {std::pair{ms, "t in ms (detected"},
                                   std::pair{ns, "Unix time in ns"}, std::pair{us, "t in us"}}) {
    const ProcessResult r = icocal("calibrate --scale 256 --input " + file);
    EXPECT_EQ(r.status, 0) << file << r.err << r.out;
    EXPECT_NE(r.out.find(note), std::string::npos) << file << r.out;
    EXPECT_NE(r.out.find("Still windows (each axis SD < 13.0 mg over 0.50 s, held ≥ 1.0 s): 12"),
              std::string::npos)
        << file << r.out;
    EXPECT_NE(r.out.find("(100.0 Hz)"), std::string::npos) << file << r.out;
  }
  // Forcing seconds on the ms file makes every step a gap: nothing is still.
  const auto forced = calibrateJson("--scale 256 --time-unit s --input " + ms);
  EXPECT_EQ(forced.value("windows", -1), 0);
  const ProcessResult bad = icocal("calibrate --time-unit minutes --input " + ms);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--time-unit takes s, ms, us or ns"), std::string::npos) << bad.err;
}

// Issue 11 item 6: `1;2,5;3` became t = 1, axes (2, 5, 3).
TEST_F(RecordingsCli, SemicolonsWorkAndDecimalCommasAreRefused) {
  std::ofstream(path("comma.csv")) << "1;2,5;3\n2;2,5;3\n";
  const ProcessResult refused = icocal("calibrate --input " + path("comma.csv"));
  EXPECT_EQ(refused.status, 1);
  EXPECT_NE(refused.err.find("decimal comma (\"2,5\")"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("decimal point"), std::string::npos) << refused.err;
  EXPECT_EQ(refused.out, "");

  const std::string semi =
      writeTour("semi.csv", 3.0, "t;x;y;z\n", [](std::FILE* f, const Sample& s) {
        std::fprintf(f, "%.3f;%.0f;%.0f;%.0f\n", s.t, s.axes[0], s.axes[1], s.axes[2]);
      });
  ProcessResult r;
  const auto j = calibrateJson("--scale 256 --input " + semi, &r);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(j.value("windows", 0), 12);
}

// The keys `inspect --json` promises, no more, no fewer.
void expectInspectKeys(const nlohmann::json& j) {
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  const std::vector<std::string> expected = {
      "damaged_blocks", "device",  "end",     "format", "gaps",  "measured_rate_hz",
      "range_g",        "rate_hz", "samples", "serial", "start", "temperature_c"};
  EXPECT_EQ(keys, expected) << j.dump(2);
}

const std::string kData = ICOCAL_TEST_DATA_DIR;

TEST_F(RecordingsCli, InspectJsonOfAnIcocalRecording) {
  const std::string in =
      writeTour("own.csv", 3.0,
                "# icocal recording\n# device: simulated ADXL345\n# serial: sim-7\n"
                "# sensitivity_per_g: 256\n# zero: 0,0,0\n# range_g: 2\n# rate_hz: 100\n"
                "t,x,y,z,temp,flags\n",
                [](std::FILE* f, const Sample& s) {
                  std::fprintf(f, "%.6f,%.0f,%.0f,%.0f,%.1f,0\n", 1.7e9 + s.t, s.axes[0], s.axes[1],
                               s.axes[2], 20.0 + s.t / 100.0);
                });
  const ProcessResult r = icocal("inspect --json " + in);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  expectInspectKeys(j);
  EXPECT_EQ(j["format"], "csv");
  EXPECT_EQ(j["device"], "simulated ADXL345");
  EXPECT_EQ(j["serial"], "sim-7");
  EXPECT_EQ(j["rate_hz"], 100.0);
  EXPECT_NEAR(j["measured_rate_hz"].get<double>(), 100.0, 0.01);
  EXPECT_EQ(j["range_g"], 2.0);
  // 1.7e9 s is 2023-11-14 22:13:20 UTC; the tour starts within its first 10 ms.
  EXPECT_EQ(j["start"].get<std::string>().rfind("2023-11-14T22:13:20.0", 0), 0u) << j.dump(2);
  EXPECT_EQ(j["start"].get<std::string>().back(), 'Z');
  EXPECT_EQ(j["gaps"], 0);
  EXPECT_EQ(j["damaged_blocks"], 0);
  std::ifstream text(in);
  const std::size_t rows = std::size_t(std::count(std::istreambuf_iterator<char>(text),
                                                  std::istreambuf_iterator<char>(), '\n')) -
                           8;
  EXPECT_EQ(j["samples"].get<std::size_t>(), rows);
  ASSERT_TRUE(j["temperature_c"].is_array());
  EXPECT_NEAR(j["temperature_c"][0].get<double>(), 20.0, 0.051);
}

// The sample files of formats.md §4, through the same command.
TEST_F(RecordingsCli, InspectJsonOfTheWearablesSampleFiles) {
  struct Expected {
    const char* file;
    const char* format;
    std::size_t samples;
    std::uint64_t damaged;
    double rate_hz, range_g;
    const char* start_prefix;  // to the 10 ms (the readers' timing models differ by 10–17 ms)
  };
  const Expected cases[] = {
      {"ggirread_ax3_testfile.cwa", "cwa", 17400, 0, 100, 8, "2019-02-26T10:55:05.9"},
      {"ggirread_ax3_testfile_corrupt_blocks_0_13_14_142_143_144.cwa", "cwa", 17400 - 6 * 120, 6,
       100, 8, "2019-02-26T10:55:0"},
      {"ggir_actigraph_testfile.gt3x", "gt3x", 17640, 0, 30, 8, "2020-08-26T"},
      {"skdh_gnactv_sample.bin", "geneactiv-bin", 900, 0, 50, 8, "2019-05-21T"},
  };
  for (const Expected& e : cases) {
    const ProcessResult r = icocal("inspect --json " + kData + "/" + e.file);
    ASSERT_EQ(r.status, 0) << e.file << r.err;
    const auto j = nlohmann::json::parse(r.out);
    expectInspectKeys(j);
    EXPECT_EQ(j["format"], e.format) << e.file;
    EXPECT_EQ(j["samples"].get<std::size_t>(), e.samples) << e.file;
    EXPECT_EQ(j["damaged_blocks"].get<std::uint64_t>(), e.damaged) << e.file;
    EXPECT_EQ(j["rate_hz"].get<double>(), e.rate_hz) << e.file;
    EXPECT_EQ(j["range_g"].get<double>(), e.range_g) << e.file;
    ASSERT_TRUE(j["start"].is_string()) << e.file << j.dump(2);
    EXPECT_EQ(j["start"].get<std::string>().rfind(e.start_prefix, 0), 0u) << e.file << j.dump(2);
    EXPECT_TRUE(j["measured_rate_hz"].is_number()) << e.file;
  }
  // The AX3's temperature range (raw 258–261) and its measured rate (98.86 Hz effective).
  const auto ax3 =
      nlohmann::json::parse(icocal("inspect --json " + kData + "/ggirread_ax3_testfile.cwa").out);
  ASSERT_TRUE(ax3["temperature_c"].is_array());
  EXPECT_NEAR(ax3["temperature_c"][0].get<double>(), 25.59, 0.01);
  EXPECT_NEAR(ax3["temperature_c"][1].get<double>(), 26.46, 0.01);
  EXPECT_NEAR(ax3["measured_rate_hz"].get<double>(), 98.86, 0.05);
  EXPECT_EQ(ax3["device"].get<std::string>().rfind("AX3", 0), 0u) << ax3.dump(2);
  // The gt3x file has 23 idle-sleep gaps and no temperature.
  const auto gt3x = nlohmann::json::parse(
      icocal("inspect --json " + kData + "/ggir_actigraph_testfile.gt3x").out);
  EXPECT_EQ(gt3x["gaps"], 23);
  // Local wall-clock time with the file's zone: 10:09 at +02:00 (08:09 UTC).
  EXPECT_EQ(gt3x["start"], "2020-08-26T10:09:00.000+02:00");
  EXPECT_TRUE(gt3x["temperature_c"].is_null());
  // A text file that is not a recording, and a missing one: refused on stderr.
  std::ofstream(path("notes.txt")) << "hello world\n";
  const ProcessResult bad = icocal("inspect " + path("notes.txt"));
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("x, y and z"), std::string::npos) << bad.err;
  EXPECT_EQ(icocal("inspect " + path("missing.cwa")).status, 1);
}

// Reads a converted CSV back: its header and rows of numbers.
std::vector<std::vector<std::string>> readCsv(const std::string& p, std::string* header) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, *header);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(f);
    if (!line.empty() && line.back() == ',') fields.push_back("");
    rows.push_back(fields);
  }
  return rows;
}

TEST_F(RecordingsCli, ConvertACwaFileToCsvInG) {
  const std::string out = path("ax3.csv");
  const ProcessResult r =
      icocal("convert --input " + kData + "/ggirread_ax3_testfile.cwa" + " --output " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  std::string header;
  const auto rows = readCsv(out, &header);
  EXPECT_EQ(header, "t,x,y,z,temperature");
  ASSERT_EQ(rows.size(), 17400u);
  // formats.md §4: the first samples in g, the first time 2019-02-26 10:55:05.9858 UTC.
  ASSERT_EQ(rows[0].size(), 5u);
  EXPECT_EQ(std::stod(rows[0][1]), 0.328125);
  EXPECT_EQ(std::stod(rows[0][2]), 0.984375);
  EXPECT_EQ(std::stod(rows[0][3]), 0.203125);
  EXPECT_EQ(std::stod(rows[2][1]), 0.875);
  EXPECT_NEAR(std::stod(rows[0][0]), 1551178505.9858, 0.02);
  // µs resolution: six decimals, always.
  EXPECT_EQ(rows[0][0].size() - rows[0][0].find('.'), 7u) << rows[0][0];
  const double temperature = std::stod(rows[0][4]);
  EXPECT_GE(temperature, 25.5);
  EXPECT_LE(temperature, 26.5);
  // The damaged copy: the same file less its 6 bad blocks, the skips listed, exit status 3.
  const ProcessResult damaged =
      icocal("convert --input " + kData +
             "/ggirread_ax3_testfile_corrupt_blocks_0_13_14_142_143_144.cwa --output " +
             path("damaged.csv"));
  EXPECT_EQ(damaged.status, 3) << damaged.err;
  EXPECT_EQ(readCsv(path("damaged.csv"), &header).size(), 17400u - 6 * 120);
  EXPECT_NE(damaged.err.find("skipped"), std::string::npos) << damaged.err;
}

TEST_F(RecordingsCli, ConvertCsvUncalibratedAndCalibrated) {
  const std::string in =
      writeTour("counts.csv", 3.0, "# sensitivity_per_g: 256\nt,x,y,z\n", secondsRow);
  const std::string raw = path("raw.csv");
  ProcessResult r = icocal("convert --input " + in + " --output " + raw);
  ASSERT_EQ(r.status, 0) << r.err;
  std::string header;
  const auto rows = readCsv(raw, &header);
  EXPECT_EQ(header, "t,x,y,z,temperature");
  std::ifstream src(in);
  std::string line;
  std::getline(src, line);
  std::getline(src, line);
  std::size_t k = 0;
  while (std::getline(src, line)) {
    ASSERT_LT(k, rows.size());
    double t, x, y, z;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &t, &x, &y, &z), 4);
    ASSERT_EQ(rows[k].size(), 5u) << k;
    EXPECT_NEAR(std::stod(rows[k][0]), t, 5e-7);
    EXPECT_NEAR(std::stod(rows[k][1]), x / 256.0, 5e-10);
    EXPECT_NEAR(std::stod(rows[k][3]), z / 256.0, 5e-10);
    EXPECT_EQ(rows[k][4], "");  // no temperature in the input
    ++k;
  }
  EXPECT_EQ(k, rows.size());

  // With --cal: exactly the values `apply` writes with the same calibration.
  const std::string cal = path("cal.icocal.json");
  ASSERT_EQ(icocal("calibrate --input " + in + " --out " + cal).status, 0);
  r = icocal("convert --input " + in + " --output " + path("cal.csv") + " --cal " + cal);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_EQ(
      icocal("apply --quiet --cal " + cal + " --input " + in + " --output " + path("applied.csv"))
          .status,
      0);
  const auto converted = readCsv(path("cal.csv"), &header);
  const auto applied = readCsv(path("applied.csv"), &header);
  EXPECT_EQ(header, "t,x,y,z");
  ASSERT_EQ(converted.size(), applied.size());
  for (std::size_t i = 0; i < converted.size(); ++i)
    for (int a = 1; a <= 3; ++a) ASSERT_EQ(converted[i][a], applied[i][a]) << i;
  // The calibrated rows are not the raw ones.
  EXPECT_NE(converted[0][1], rows[0][1]);
}

}  // namespace
}  // namespace icocal
