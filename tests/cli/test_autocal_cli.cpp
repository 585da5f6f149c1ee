// `icocal autocal` and `icocal simulate` as a user runs them: real .cwa and CSV files on disk,
// a real process, GNU parallel for a cohort.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/capture/simulator.hpp"
#include "tests/support/cli_test.hpp"

namespace icocal {
namespace {

using test_support::CliTest;
using test_support::slurp;
using Json = nlohmann::json;

class AutocalCli : public CliTest {
 protected:
  /// A simulated recording (small: 1 day at 12.5 Hz unless told otherwise).
  void simulate(const std::string& name, const std::string& extra = "--days 1 --rate 12.5") {
    const auto r = icocal("simulate --out " + path(name) + " " + extra);
    ASSERT_EQ(r.status, 0) << r.err;
  }
};

TEST_F(AutocalCli, RecoversTheTruthOfASimulatedCwaAndWritesAFileApplyAndInfoRead) {
  simulate("wrist.cwa", "--days 2 --rate 25 --seed 4 --truth " + path("truth.json"));
  const auto r =
      icocal("autocal --input " + path("wrist.cwa") + " --json --out " + path("c.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const Json j = Json::parse(r.out);
  for (const char* key :
       {"S", "O", "temperature_coefficients", "reference_temperature_c", "stderr", "windows",
        "windows_excluded", "hours_used", "sphere_covered", "axis_range_g", "error_before_mg",
        "error_after_mg", "d_efficiency", "g_efficiency", "suggested_targets", "model", "held",
        "verdict", "seconds"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["format"], "cwa");
  EXPECT_TRUE(j["verdict"]["good_enough"].get<bool>()) << r.out;
  EXPECT_EQ(j["verdict"]["qc_message"], "recalibration done, no problems detected");
  EXPECT_TRUE(j["sphere_covered"].get<bool>());
  EXPECT_NEAR(j["hours_used"].get<double>(), 48.0, 0.1);
  EXPECT_LT(j["error_after_mg"].get<double>(), 3.0);
  EXPECT_EQ(j["stderr"].size(), 12u);
  const Json truth = Json::parse(slurp(path("truth.json")));
  // O at the fit's T0: O_true + K (T0 − 26 °C).
  const double t0 = j["reference_temperature_c"].get<double>();
  for (int k = 0; k < 3; ++k) {
    const double se_s = j["stderr"][std::size_t(k == 0 ? 0 : k == 1 ? 3 : 5)].get<double>();
    EXPECT_NEAR(j["S"][k][k].get<double>(), truth["S"][k][k].get<double>(), 4 * se_s) << k;
    const double k_true = truth["temperature_coefficients"][k].get<double>();
    const double o_true = truth["O"][k].get<double>() + k_true * (t0 - 26.0);
    EXPECT_NEAR(j["O"][k].get<double>(), o_true, 4 * j["stderr"][std::size_t(6 + k)].get<double>());
    EXPECT_NEAR(j["temperature_coefficients"][k].get<double>(), k_true,
                4 * j["stderr"][std::size_t(9 + k)].get<double>());
  }
  // The file: its temperature term and source, read back by info and used by apply.
  const Json file = Json::parse(slurp(path("c.icocal.json")));
  EXPECT_TRUE(file.contains("temperature"));
  EXPECT_EQ(file["sources"][0]["kind"], "free-living");
  EXPECT_FALSE(file.contains("failed"));
  const auto info = icocal("info " + path("c.icocal.json"));
  EXPECT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("+ temperature: A = S (V + O + K (T − T0))"), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("  Kz  = "), std::string::npos) << info.out;
  EXPECT_NE(info.out.find(" mg/°C"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("  T0  = "), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("Source      free-living: " + path("wrist.cwa")), std::string::npos)
      << info.out;
}

TEST_F(AutocalCli, DegenerateInputsGiveAVerdictAnExitStatusAndNoFile) {
  // No still epoch: a CSV of motion.
  {
    std::ofstream f(path("moving.csv"));
    f << "t,x,y,z\n";
    for (int i = 0; i < 6000; ++i)
      f << i * 0.01 << ',' << std::sin(i * 0.3) << ',' << std::cos(i * 0.2) << ",0.5\n";
  }
  auto r = icocal("autocal --input " + path("moving.csv") + " --out " + path("a.json"));
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("no non-movement data"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(path("a.json")));
  // One row.
  {
    std::ofstream f(path("one.csv"));
    f << "t,x,y,z\n0,0,0,1\n";
  }
  r = icocal("autocal --input " + path("one.csv") + " --json --out " + path("b.json"));
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  EXPECT_FALSE(Json::parse(r.out)["verdict"]["good_enough"].get<bool>());
  EXPECT_FALSE(std::filesystem::exists(path("b.json")));
  // Non-wear only: a device on a table repeating one reading for a day.
  simulate("table.cwa", "--days 1 --rate 12.5 --only table");
  r = icocal("autocal --input " + path("table.cwa") + " --json --out " + path("c.json"));
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  Json j = Json::parse(r.out);
  EXPECT_EQ(j["verdict"]["qc_message"],
            "recalibration not done because no non-movement data available");
  EXPECT_GT(j["windows_excluded"]["idle"].get<int>(), 8000);
  EXPECT_FALSE(std::filesystem::exists(path("c.json")));
  // One side of the sphere.
  simulate("up.cwa", "--days 1 --rate 12.5 --only still-up");
  r = icocal("autocal --input " + path("up.cwa") + " --json --out " + path("d.json"));
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  j = Json::parse(r.out);
  EXPECT_EQ(j["verdict"]["qc_message"],
            "recalibration not done because not enough points on all sides of the sphere");
  EXPECT_FALSE(j["suggested_targets"].empty());
  EXPECT_FALSE(std::filesystem::exists(path("d.json")));
  // --force writes it, marked failed with the reasons, when there is a fit at all.
  r = icocal("autocal --input " + path("up.cwa") + " --force --out " + path("d.json"));
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  if (std::filesystem::exists(path("d.json"))) {
    const Json file = Json::parse(slurp(path("d.json")));
    EXPECT_TRUE(file["failed"].get<bool>());
    EXPECT_FALSE(file["failed_reasons"].empty());
  }
  // Bad options: exit 2.
  EXPECT_EQ(icocal("autocal --input " + path("up.cwa") + " --temperature maybe").status, 2);
  EXPECT_EQ(icocal("autocal " + path("up.cwa") + " " + path("table.cwa")).status, 2);
}

TEST_F(AutocalCli, ACohortWithJobsAndASummaryResumes) {
  simulate("p1.cwa", "--days 1 --rate 12.5 --seed 1");
  simulate("p2.cwa", "--days 1 --rate 12.5 --seed 2");
  simulate("p3.cwa", "--days 1 --rate 12.5 --only table");
  const std::string inputs = path("p1.cwa") + " " + path("p2.cwa") + " " + path("p3.cwa");
  auto r = icocal("autocal " + inputs + " --jobs 2 --out-dir " + path("out") + " --summary " +
                  path("summary.csv"));
  EXPECT_EQ(r.status, 3) << r.out << r.err;  // p3 fails
  EXPECT_TRUE(std::filesystem::exists(path("out/p1.icocal.json")));
  EXPECT_TRUE(std::filesystem::exists(path("out/p2.icocal.json")));
  EXPECT_FALSE(std::filesystem::exists(path("out/p3.icocal.json")));
  EXPECT_TRUE(std::filesystem::exists(path("out/p3.autocal.json")));
  const std::string summary = slurp(path("summary.csv"));
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 4) << summary;
  EXPECT_EQ(summary.rfind("file,format,device,serial,start,hours,windows,error_before_mg", 0), 0u);
  EXPECT_NE(summary.find("no non-movement data"), std::string::npos);
  // Again: everything is skipped; after touching one input only it is redone.
  r = icocal("autocal " + inputs + " --out-dir " + path("out"));
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 3);
  std::size_t skipped = 0;
  for (auto at = r.out.find("skipped"); at != std::string::npos; at = r.out.find("skipped", at + 1))
    ++skipped;
  EXPECT_EQ(skipped, 3u) << r.out;
  EXPECT_NE(r.out.find("p1.cwa: skipped"), std::string::npos) << r.out;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::filesystem::last_write_time(path("p2.cwa"), std::filesystem::file_time_type::clock::now());
  r = icocal("autocal " + inputs + " --out-dir " + path("out"));
  EXPECT_NE(r.out.find("p1.cwa: skipped"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("p2.cwa: skipped"), std::string::npos) << r.out;
}

TEST_F(AutocalCli, GnuParallelRunsOneProcessPerFileAndTheSummaryFollows) {
  simulate("q1.cwa", "--days 1 --rate 12.5 --seed 5");
  simulate("q2.cwa", "--days 1 --rate 12.5 --seed 6");
  const std::string inputs = path("q1.cwa") + " " + path("q2.cwa");
  auto r = sh("parallel -j 2 " + std::string(ICOCAL_CLI) + " autocal {} --out-dir " + path("res") +
              " ::: " + inputs);
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  r = icocal("autocal " + inputs + " --out-dir " + path("res") + " --summary " + path("s.csv"));
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("q1.cwa: skipped"), std::string::npos) << r.out;
  const std::string summary = slurp(path("s.csv"));
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 3) << summary;
  EXPECT_NE(summary.find("good enough"), std::string::npos);
}

// Issue 13: a 7-day recording with --out in at most 64 MB. Memory grows with the number of
// 10 s epochs, not the rate, so 12.5 Hz is as hard as 100 Hz here and 8 times quicker to make.
// The calibration file stores still bouts, not every epoch (18.8 MB and 106 MB peak before).
TEST_F(AutocalCli, AWeekWithOutStaysUnder64MbAndItsFileReadsBack) {
  simulate("week.cwa", "--days 7 --rate 12.5 --seed 11");
  const auto r =
      icocal("autocal --input " + path("week.cwa") + " --json --out " + path("week.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  rusage children{};
  ASSERT_EQ(::getrusage(RUSAGE_CHILDREN, &children), 0);
#if !defined(__SANITIZE_ADDRESS__)  // ASan's shadow memory is not the program's
  EXPECT_LE(children.ru_maxrss, 64 * 1024) << "peak RSS in kB";
#endif
  const Json j = Json::parse(r.out);
  const Json file = Json::parse(slurp(path("week.icocal.json")));
  const std::size_t epochs = j["windows"].get<std::size_t>();
  EXPECT_GT(epochs, 40000u);
  EXPECT_LT(file["observations"].size(), epochs / 20);
  EXPECT_EQ(file["sources"][0]["observations"].get<std::size_t>(), epochs);
  EXPECT_LT(std::filesystem::file_size(path("week.icocal.json")), 2u << 20);
  const auto info = icocal("info " + path("week.icocal.json"));
  EXPECT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("still bouts of " + std::to_string(epochs) + " still epochs"),
            std::string::npos)
      << info.out;
}

/// Rows 0, stride, 2·stride, … of a CSV t,x,y,z[,temperature] written by apply or convert
/// (header skipped, empty cells NaN), and in *count the number of rows.
std::vector<std::vector<double>> csvRows(const std::string& text, std::size_t stride = 1,
                                         std::size_t* count = nullptr) {
  std::vector<std::vector<double>> rows;
  std::size_t n = 0;
  std::size_t at = text.find('\n');
  while (at != std::string::npos && at + 1 < text.size()) {
    const std::size_t end = text.find('\n', at + 1);
    if (n++ % stride == 0) {
      std::vector<double> row;
      std::istringstream cells(text.substr(at + 1, end - at - 1));
      std::string cell;
      while (std::getline(cells, cell, ',')) row.push_back(cell.empty() ? NAN : std::stod(cell));
      rows.push_back(row);
    }
    at = end;
  }
  if (count) *count = n;
  return rows;
}

TEST_F(AutocalCli, ApplyAndConvertUseTheTemperatureTermAndRefuseAFailedFile) {
  simulate("d.cwa", "--days 1 --rate 12.5 --seed 7");
  auto r = icocal("autocal --input " + path("d.cwa") + " --json --out " + path("c.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const Json fit = Json::parse(r.out);
  const Json file = Json::parse(slurp(path("c.icocal.json")));
  ASSERT_TRUE(file["temperature"].is_object());
  r = icocal("apply --cal " + path("c.icocal.json") + " --input " + path("d.cwa") + " --output " +
             path("a.csv"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("temperature term K = ("), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1080000 samples at their own temperature"), std::string::npos) << r.err;
  ASSERT_EQ(icocal("convert --input " + path("d.cwa") + " --output " + path("raw.csv")).status, 0);

  // Every 997th row: A = S (V + O + K (T - T0)) from the file's numbers and the raw values.
  std::size_t applied_rows = 0, raw_rows = 0;
  const auto applied = csvRows(slurp(path("a.csv")), 997, &applied_rows);
  const auto raw = csvRows(slurp(path("raw.csv")), 997, &raw_rows);
  ASSERT_EQ(applied_rows, 1080000u);
  ASSERT_EQ(raw_rows, applied_rows);
  const auto first = csvRows(slurp(path("raw.csv")).substr(0, 100000));  // for the files below
  ASSERT_GE(first.size(), 1000u);
  const double t0 = file["temperature"]["reference_c"].get<double>();
  double largest_term_g = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    ASSERT_EQ(raw[i].size(), 5u);
    ASSERT_EQ(applied[i].size(), 5u);
    const double temperature = raw[i][4];
    EXPECT_EQ(applied[i][4], temperature);
    double u[3];
    for (int k = 0; k < 3; ++k) {
      const double term =
          file["temperature"]["coefficients_g_per_c"][k].get<double>() * (temperature - t0);
      u[k] = raw[i][1 + k] + file["O"][k].get<double>() + term;
      largest_term_g = std::max(largest_term_g, std::abs(term));
    }
    for (int row = 0; row < 3; ++row) {
      double a = 0;
      for (int k = 0; k < 3; ++k) a += file["S"][row][k].get<double>() * u[k];
      EXPECT_NEAR(applied[i][1 + row], a, 2e-9) << "row " << i << " axis " << row;
    }
  }
  EXPECT_GT(largest_term_g, 1e-3);  // the term matters: leaving it out fails the check above

  // autocal of the applied output finds what the fit said: the error left after calibration.
  r = icocal("autocal --input " + path("a.csv") + " --json");
  const Json again = Json::parse(r.out);
  EXPECT_NEAR(again["error_before_mg"].get<double>(), fit["error_after_mg"].get<double>(), 0.01)
      << r.out;

  // A recording without temperature: refused, unless told the temperature.
  {
    std::ofstream f(path("notemp.csv"));
    f.precision(17);
    f << "t,x,y,z\n";
    for (std::size_t i = 0; i < 1000; ++i)
      f << first[i][0] << ',' << first[i][1] << ',' << first[i][2] << ',' << first[i][3] << '\n';
  }
  r = icocal("apply --cal " + path("c.icocal.json") + " --input " + path("notemp.csv") +
             " --output " + path("b.csv"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("has a temperature term"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--temperature C"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("b.csv")));
  r = icocal("convert --cal " + path("c.icocal.json") + " --input " + path("notemp.csv") +
             " --output " + path("b.csv"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("b.csv")));
  r = icocal("apply --cal " + path("c.icocal.json") + " --input " + path("notemp.csv") +
             " --output " + path("b.csv") + " --temperature 25");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("1000 samples without one at 25 °C"), std::string::npos) << r.err;
  EXPECT_EQ(csvRows(slurp(path("b.csv"))).size(), 1000u);

  // One empty temperature cell: refused, naming its line, and nothing written.
  {
    std::ofstream f(path("gap.csv"));
    f.precision(17);
    f << "t,x,y,z,temperature\n";
    for (std::size_t i = 0; i < 1000; ++i) {
      f << first[i][0] << ',' << first[i][1] << ',' << first[i][2] << ',' << first[i][3] << ',';
      if (i != 498) f << first[i][4];
      f << '\n';
    }
  }
  r = icocal("apply --cal " + path("c.icocal.json") + " --input " + path("gap.csv") + " --output " +
             path("g.csv"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("line 500 of"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("g.csv")));
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find("g.csv.tmp"), std::string::npos);

  // A file marked failed (as autocal --force writes it) is refused by apply and convert.
  Json failed = file;
  failed["failed"] = true;
  failed["failed_reasons"] = {"not enough points on all sides of the sphere"};
  std::ofstream(path("f.icocal.json")) << failed.dump(1);
  r = icocal("apply --cal " + path("f.icocal.json") + " --input " + path("d.cwa") + " --output " +
             path("f.csv"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("marked failed (not enough points on all sides of the sphere)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("f.csv")));
  r = icocal("convert --cal " + path("f.icocal.json") + " --input " + path("gap.csv") +
             " --output " + path("f.csv"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("f.csv")));
  r = icocal("apply --cal " + path("f.icocal.json") + " --input " + path("notemp.csv") +
             " --output " + path("f.csv") + " --allow-failed --temperature 30");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("is marked failed; it was applied only because of --allow-failed"),
            std::string::npos)
      << r.err;
}

// Issue 15: --cal auto takes the _icocal key that `icocal send` puts in an AX3's metadata and the
// device writes into its next recording's header. simulate --key-from writes such a header.
TEST_F(AutocalCli, CalAutoUsesTheKeyInTheRecordingsHeaderAndSendRefusesATemperatureTerm) {
  simulate("d.cwa", "--days 1 --rate 12.5 --seed 7");
  auto r = icocal("autocal --input " + path("d.cwa") + " --temperature off --out " +
                  path("so.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  simulate("k.cwa", "--days 1 --rate 12.5 --seed 7 --key-from " + path("so.icocal.json"));
  r = icocal("apply --cal auto --input " + path("k.cwa") + " --output " + path("auto.csv"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("calibrated with the _icocal key in its header"), std::string::npos)
      << r.err;
  ASSERT_EQ(icocal("apply -q --cal " + path("so.icocal.json") + " --input " + path("k.cwa") +
                   " --output " + path("file.csv"))
                .status,
            0);
  ASSERT_EQ(
      icocal("convert -q --cal auto --input " + path("k.cwa") + " --output " + path("conv.csv"))
          .status,
      0);
  // The key keeps 7 significant digits: the same values to 1 µg, and not the raw ones.
  std::size_t n_auto = 0, n_file = 0, n_conv = 0;
  const auto from_key = csvRows(slurp(path("auto.csv")), 1009, &n_auto);
  const auto from_file = csvRows(slurp(path("file.csv")), 1009, &n_file);
  const auto converted = csvRows(slurp(path("conv.csv")), 1009, &n_conv);
  ASSERT_EQ(n_auto, 1080000u);
  ASSERT_EQ(n_file, n_auto);
  ASSERT_EQ(n_conv, n_auto);
  for (std::size_t i = 0; i < from_key.size(); ++i)
    for (int k = 1; k <= 3; ++k) {
      EXPECT_NEAR(from_key[i][k], from_file[i][k], 1e-6) << i;
      EXPECT_NEAR(converted[i][k], from_file[i][k], 1e-6) << i;
    }
  // A recording without a key is refused with what to do, and nothing is written.
  r = icocal("apply --cal auto --input " + path("d.cwa") + " --output " + path("none.csv"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no _icocal key"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("give --cal FILE"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("none.csv")));
  // A calibration with a temperature term cannot travel in the key (S and O only): send and
  // simulate --key-from refuse it before touching a device or a file.
  ASSERT_EQ(icocal("autocal --input " + path("d.cwa") + " --out " + path("k.icocal.json")).status,
            0);
  r = icocal("send --cal " + path("k.icocal.json") + " --source axivity:" + path("no-such-port"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("has a temperature term"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cannot carry"), std::string::npos) << r.err;
  r = icocal("simulate --out " + path("x.cwa") + " --days 1 --rate 12.5 --key-from " +
             path("k.icocal.json"));
  EXPECT_EQ(r.status, 1);
  EXPECT_FALSE(std::filesystem::exists(path("x.cwa")));
}

// calibrate --cal FILE|auto: the calibration in use (a file, or the key in the .cwa header),
// on the same still poses as the new fit, so the user sees whether it still holds.
TEST_F(AutocalCli, CalibrateCalAutoShowsTheErrorOfTheCalibrationInUseBesideTheNewFit) {
  simulate("d.cwa", "--days 1 --rate 12.5 --seed 7");
  ASSERT_EQ(icocal("autocal --input " + path("d.cwa") + " --temperature off --out " +
                   path("so.icocal.json"))
                .status,
            0);
  // Another sensor's calibration: what a device carries after a mix-up or a large drift.
  simulate("other.cwa", "--days 1 --rate 12.5 --seed 7 --truth-seed 99");
  ASSERT_EQ(icocal("autocal --input " + path("other.cwa") + " --temperature off --out " +
                   path("other.icocal.json"))
                .status,
            0);
  simulate("k.cwa", "--days 1 --rate 12.5 --seed 7 --key-from " + path("so.icocal.json"));
  simulate("wrong.cwa", "--days 1 --rate 12.5 --seed 7 --key-from " + path("other.icocal.json"));

  auto r = icocal("calibrate --input " + path("k.cwa") + " --cal auto --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const Json own = Json::parse(r.out);
  ASSERT_TRUE(own.contains("calibration_in_use")) << r.out;
  const Json& in_use = own["calibration_in_use"];
  EXPECT_EQ(in_use["source"], "the _icocal key in its header");
  EXPECT_EQ(in_use["poses"].get<std::size_t>(), own["windows"].get<std::size_t>());
  EXPECT_GT(in_use["poses"].get<std::size_t>(), 20u);
  // The device's own calibration: within 1 mg RMS of a fit made on these very poses.
  const double fit_mg = in_use["fit_rms_mg"].get<double>();
  EXPECT_NEAR(fit_mg, 1000.0 * std::sqrt(own["mse_after_g2"].get<double>()), 1e-9);
  EXPECT_LT(in_use["rms_mg"].get<double>(), fit_mg + 1.0) << r.out;
  EXPECT_GT(in_use["rms_mg"].get<double>(), 0.5) << r.out;
  EXPECT_TRUE(in_use["still_good"].get<bool>()) << r.out;
  // --cal FILE gives the same figure (the key keeps 7 significant digits).
  r = icocal("calibrate --input " + path("k.cwa") + " --cal " + path("so.icocal.json") + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NEAR(Json::parse(r.out)["calibration_in_use"]["rms_mg"].get<double>(),
              in_use["rms_mg"].get<double>(), 1e-3);
  r = icocal("calibrate --input " + path("k.cwa") + " --cal auto");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Calibration in use: the _icocal key in its header"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("it is still good"), std::string::npos) << r.out;

  // Another sensor's key: the error under it is far above the new fit's, and said so.
  r = icocal("calibrate --input " + path("wrong.cwa") + " --cal auto --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const Json wrong = Json::parse(r.out);
  EXPECT_GT(wrong["calibration_in_use"]["rms_mg"].get<double>(),
            wrong["calibration_in_use"]["fit_rms_mg"].get<double>() + 3.0)
      << r.out;
  EXPECT_FALSE(wrong["calibration_in_use"]["still_good"].get<bool>());
  r = icocal("calibrate --input " + path("wrong.cwa") + " --cal auto");
  EXPECT_NE(r.out.find("has drifted"), std::string::npos) << r.out;

  // No key: refused with the reason, nothing calibrated.
  r = icocal("calibrate --input " + path("d.cwa") + " --cal auto");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no _icocal key"), std::string::npos) << r.err;
}

TEST_F(AutocalCli, FitLearnsTemperatureFromGgirsWindows) {
  const std::string table = std::string(ICOCAL_TEST_DATA_DIR) + "/ggir_spheredata.csv";
  auto r = icocal("fit --input " + table +
                  " --temperature --columns meanx,meany,meanz,temperature --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_LE(j["error_after_mg"].get<double>(), 1.85);
  EXPECT_EQ(j["temperature_coefficients"].size(), 3u);
  r = icocal("fit --input " + table + " --columns meanx,meany,nope");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no column 'nope'"), std::string::npos) << r.err;
}

// Issue 13: `calibrate --prior`: a free-living recording's still bouts and a desk recording of
// the same device in one fit, each observation with its own noise. The desk CSV is a
// simulated ADXL345 tour (counts of 1/256 g, 4 mg noise, 3° tilt errors) of the device whose
// truth `simulate --truth` wrote, at 23 °C, where its offset is O + K (23 − 26 °C).
TEST_F(AutocalCli, CalibrateWithAPriorFitsTheRecordingsBoutsAndTheDeskPosesTogether) {
  simulate("wrist.cwa", "--days 1 --rate 12.5 --seed 6 --truth " + path("truth.json"));
  const Json truth = Json::parse(slurp(path("truth.json")));
  Calibration c;
  Vec3 k_true, o_true;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.S(i, j) = truth["S"][i][j].get<double>();
    o_true(i) = truth["O"][i].get<double>();
    k_true(i) = truth["temperature_coefficients"][i].get<double>();
  }
  const double desk_c = 23.0, truth_c = truth["reference_temperature_c"].get<double>();
  c.O = o_true + k_true * (desk_c - truth_c);
  auto writeDesk = [&](const std::string& name, const std::string& header) {
    SimulatedSensor sensor = SimulatedSensor::adxl345(3);
    sensor.truth = c;
    sensor.temperature_c = static_cast<float>(desk_c);
    TourOptions tour_options;
    tour_options.hold_s = 3.0;
    tour_options.move_s = 1.5;
    tour_options.seed = 3;
    SimulatedTour tour(sensor, tour_options);
    std::ofstream out(path(name));
    out << header << "t,x,y,z,temperature\n";
    Sample s;
    while (tour.next(s))
      out << s.t << ',' << s.axes[0] << ',' << s.axes[1] << ',' << s.axes[2] << ',' << desk_c
          << '\n';
  };
  writeDesk("desk.csv", "");

  const auto desk_alone = icocal("calibrate --json --scale 256 --input " + path("desk.csv"));
  ASSERT_EQ(desk_alone.status, 0) << desk_alone.out << desk_alone.err;
  const Json alone = Json::parse(desk_alone.out);
  const auto r = icocal("calibrate --json --scale 256 --input " + path("desk.csv") + " --prior " +
                        path("wrist.cwa") + " --out " + path("both.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const Json j = Json::parse(r.out);
  ASSERT_TRUE(j.contains("prior")) << r.out;
  const std::size_t bouts = j["prior"]["bouts"].get<std::size_t>();
  EXPECT_GT(bouts, 20u);
  EXPECT_EQ(j["observations"].get<std::size_t>(), bouts + j["windows"].get<std::size_t>());
  ASSERT_TRUE(j["prior"]["temperature_coefficients"].is_array()) << r.out;
  const double t0 = j["prior"]["reference_temperature_c"].get<double>();
  // The truth at the prior's T0, within 3 standard errors (O also carries K's error × ΔT).
  for (int i = 0; i < 3; ++i) {
    const std::size_t diag = i == 0 ? 0 : i == 1 ? 3 : 5;
    const double se_s = j["stderr"][diag].get<double>();
    EXPECT_NEAR(j["S"][i][i].get<double>(), c.S(i, i), 3 * se_s) << i;
    const double o_at_t0 = o_true(i) + k_true(i) * (t0 - truth_c);
    const double se_o =
        std::hypot(j["stderr"][std::size_t(6 + i)].get<double>(), 0.0002 * std::abs(desk_c - t0));
    EXPECT_NEAR(j["O"][i].get<double>(), o_at_t0, 3 * se_o) << i;
    // The bouts add information: every standard error is below the desk's alone.
    EXPECT_LT(se_s, alone["stderr"][diag].get<double>()) << i;
    EXPECT_LT(j["stderr"][std::size_t(6 + i)].get<double>(),
              alone["stderr"][std::size_t(6 + i)].get<double>())
        << i;
  }
  // The desk (23 °C) and the bouts (20–32 °C) span more than 2 °C, but the prior's temperature
  // term moves them all to T0: no warning that the model has none.
  for (const Json& reason : j["verdict"]["reasons"])
    EXPECT_EQ(reason.get<std::string>().find("temperature changed"), std::string::npos) << reason;
  EXPECT_GT(j["temperature_span_c"].get<double>(), 2.0);
  // Outliers are named among the desk poses only, numbered from 1.
  for (const Json& k : j["verdict"]["outliers"])
    EXPECT_LE(k.get<std::size_t>(), j["windows"].get<std::size_t>());

  // The file records both sources and the recording's temperature term; info shows them.
  const Json file = Json::parse(slurp(path("both.icocal.json")));
  ASSERT_EQ(file["sources"].size(), 2u) << file.dump(1);
  EXPECT_EQ(file["sources"][0]["kind"], "free-living");
  EXPECT_EQ(file["sources"][0]["observations"].get<std::size_t>(), bouts);
  EXPECT_EQ(file["sources"][1]["kind"], "desk");
  EXPECT_EQ(file["sources"][1]["observations"], j["windows"]);
  EXPECT_TRUE(file.contains("temperature")) << file.dump(1);
  const auto info = icocal("info " + path("both.icocal.json"));
  EXPECT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("free-living"), std::string::npos) << info.out;

  // The prior as an autocal result file: the same calibration, within its standard errors.
  ASSERT_EQ(
      icocal("autocal --input " + path("wrist.cwa") + " --out " + path("fl.icocal.json")).status,
      0);
  const auto from_file = icocal("calibrate --json --scale 256 --input " + path("desk.csv") +
                                " --prior " + path("fl.icocal.json"));
  ASSERT_EQ(from_file.status, 0) << from_file.out << from_file.err;
  const Json jf = Json::parse(from_file.out);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(jf["O"][i].get<double>(), j["O"][i].get<double>(),
                2 * j["stderr"][std::size_t(6 + i)].get<double>())
        << i;

  // A desk recording of another device is refused, and says why.
  writeDesk("other.csv", "# serial: another-device\n");
  const auto other = icocal("calibrate --scale 256 --input " + path("other.csv") + " --prior " +
                            path("wrist.cwa"));
  EXPECT_EQ(other.status, 2);
  EXPECT_NE(other.err.find("belongs to one device"), std::string::npos) << other.err;
  // A prior that already holds desk poses (they would count twice), and one that does not
  // exist: refused with the reason.
  const auto combined = icocal("calibrate --scale 256 --input " + path("desk.csv") + " --prior " +
                               path("both.icocal.json"));
  EXPECT_EQ(combined.status, 1);
  EXPECT_NE(combined.err.find("counts twice"), std::string::npos) << combined.err;
  const auto missing = icocal("calibrate --scale 256 --input " + path("desk.csv") + " --prior " +
                              path("nothing.icocal.json"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("--prior"), std::string::npos) << missing.err;
}

// Autocal run again on its own calibrated output finds nothing to do, and says so: the error
// after can exceed the error before by ~1e-5 mg there (the fit's criterion is not GGIR's
// mean), which is not "recalibration does not decrease the error". Seed 4 is such a case.
TEST_F(AutocalCli, AlreadyCalibratedDataPassWithoutADoesNotDecreaseFailure) {
  simulate("s4.cwa", "--days 1 --rate 12.5 --seed 4");
  ASSERT_EQ(icocal("autocal --input " + path("s4.cwa") + " --out " + path("s4.icocal.json")).status,
            0);
  ASSERT_EQ(icocal("convert -q --input " + path("s4.cwa") + " --output " + path("c4.csv") +
                   " --cal " + path("s4.icocal.json"))
                .status,
            0);
  const auto r = icocal("autocal --json --input " + path("c4.csv"));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_TRUE(j["verdict"]["good_enough"].get<bool>()) << r.out;
  EXPECT_EQ(j["verdict"]["qc_message"], "recalibration done, no problems detected");
  EXPECT_NEAR(j["error_after_mg"].get<double>(), j["error_before_mg"].get<double>(), 0.01);
  EXPECT_LT(j["error_before_mg"].get<double>(), 2.0);  // it was calibrated
}

}  // namespace
}  // namespace icocal
