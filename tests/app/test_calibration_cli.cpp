// `icocal apply`, `info`, `export` and `report` run as processes on real files; apply checked
// against the core, its memory use and its progress bar on a real pty; the report loaded and
// printed to PDF by headless Chromium.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "core/files/calibration_file.hpp"
#include "core/files/recording.hpp"
#include "tests/support/cli_test.hpp"

#ifndef ICOCAL_CLI
#error "ICOCAL_CLI must name the icocal executable"
#endif

namespace icocal {
namespace {

namespace fs = std::filesystem;

const std::string kGolden = std::string(ICOCAL_TEST_DATA_DIR) + "/golden.icocal.json";

using test_support::CliTest;
using test_support::ProcessResult;
using test_support::slurp;

class CalibrationCli : public CliTest {
 protected:
  // A recording in counts, `t,x,y,z,temperature`, with malformed rows at the given lines.
  std::string writeRecording(const std::string& name, std::size_t rows,
                             const std::vector<std::size_t>& bad_lines = {}) {
    const std::string p = path(name);
    FILE* f = std::fopen(p.c_str(), "wb");
    EXPECT_NE(f, nullptr);
    std::mt19937_64 rng(11);
    std::uniform_int_distribution<int> counts(-500, 500);  // within ±2 g at 256/g
    std::fputs("t,x,y,z,temperature\n", f);
    std::size_t line = 2;
    for (std::size_t i = 0; i < rows; ++i, ++line) {
      if (std::find(bad_lines.begin(), bad_lines.end(), line) != bad_lines.end()) {
        std::fputs(line % 2 ? "1.5,12,oops,3,20\n" : "1.5,12\n", f);
        continue;
      }
      std::fprintf(f, "%.2f,%d,%d,%d,%.1f\n", double(i) * 0.01, counts(rng), counts(rng),
                   counts(rng), 20.0 + double(i % 50) * 0.1);
    }
    std::fclose(f);
    return p;
  }
};

// Every output row is the core's calibration of the same input row, t and temperature as read.
TEST_F(CalibrationCli, ApplyMatchesTheCoreAndReportsMalformedRows) {
  const std::string in = writeRecording("rec.csv", 20000, {5, 1234, 19999});
  const std::string out = path("calibrated.csv");
  const auto r = icocal("apply --cal " + kGolden + " --input " + in + " --output " + out);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("rec.csv:5 skipped: field 'y' is not a number"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rec.csv:1234 skipped: expected at least 5 fields, found 2"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("rec.csv:19999 skipped"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("3 malformed rows"), std::string::npos) << r.err;

  auto cal = readCalibrationFile(kGolden);
  ASSERT_TRUE(cal.ok()) << cal.error().message;
  auto raw = RecordingReader::open(in);
  auto calibrated = RecordingReader::open(out);
  ASSERT_TRUE(raw.ok() && calibrated.ok());
  EXPECT_EQ(calibrated->layout().column_names,
            (std::vector<std::string>{"t", "x", "y", "z", "temperature"}));
  Sample s, a;
  std::size_t n = 0;
  double worst = 0;
  while (raw->next(s)) {
    ASSERT_TRUE(calibrated->next(a)) << "output ends early at sample " << n;
    const Vec3 expected = cal->calibratedG(s);
    ASSERT_EQ(a.t, s.t) << n;
    ASSERT_EQ(a.temperature, s.temperature) << n;
    for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(a.axes[i] - expected(i)));
    ++n;
  }
  EXPECT_FALSE(calibrated->next(a));
  EXPECT_EQ(n, 20000u - 3u);
  EXPECT_LE(worst, 5e-10 + 1e-15);  // 9 decimals in g: rounding only
  EXPECT_GT(worst, 0.0);            // (and it is rounded: the test would see a wrong scale)
  EXPECT_EQ(calibrated->malformedCount(), 0u);
}

TEST_F(CalibrationCli, ApplyOfACleanFileExitsZeroAndWorksThroughPipes) {
  const std::string in = writeRecording("clean.csv", 500);
  const auto r =
      icocal("apply --cal " + kGolden + " --input " + in + " --output " + path("out.csv"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("500 samples"), std::string::npos) << r.err;
  const auto piped =
      sh("cat " + in + " | " + ICOCAL_CLI + " apply -q --cal " + kGolden + " --input - --output -");
  EXPECT_EQ(piped.status, 0) << piped.err;
  EXPECT_EQ(piped.out, slurp(path("out.csv")));
  EXPECT_EQ(piped.err, "");
}

TEST_F(CalibrationCli, ApplyWarnsAboutSaturatedSamples) {
  std::ofstream(path("sat.csv")) << "t,x,y,z\n0,0,0,256\n0.01,0,0,600\n0.02,-512,0,0\n";
  const auto r = icocal("apply --cal " + kGolden + " --input " + path("sat.csv") + " --output " +
                        path("o.csv"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("2 samples reach the sensor's range of 2 g (first on line 3)"),
            std::string::npos)
      << r.err;
}

TEST_F(CalibrationCli, ApplyRefusalsLeaveNoOutput) {
  const std::string in = writeRecording("rec.csv", 100);
  const std::string out = path("out.csv");
  // A calibration file with an unknown version.
  std::string text = slurp(kGolden);
  text.replace(text.find("\"version\": 1"), 12, "\"version\": 7");
  std::ofstream(path("v7.icocal.json")) << text;
  auto r = icocal("apply --cal " + path("v7.icocal.json") + " --input " + in + " --output " + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("'version' is 7"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = icocal("apply --cal " + kGolden + " --input " + path("missing.csv") + " --output " + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("missing.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  std::ofstream(path("garbage.bin"), std::ios::binary) << std::string("\x01\x02\xff\xfe zz", 7);
  r = icocal("apply --cal " + kGolden + " --input " + path("garbage.bin") + " --output " + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("without x, y and z"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = icocal("apply --cal " + kGolden + " --input " + in + " --output " + in);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(in).substr(0, 20), "t,x,y,z,temperature\n");
  // No temporary files left behind.
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

struct PtyRun {
  int status = -1;
  std::string tty;  ///< everything the program wrote to its terminal
  long max_rss_kib = 0;
};

// Runs `icocal apply` with a pty as its terminal (stdin, stdout, stderr).
PtyRun applyOnPty(const std::string& in, const std::string& out) {
  PtyRun run;
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) return run;
  if (pid == 0) {
    ::execl(ICOCAL_CLI, ICOCAL_CLI, "apply", "--cal", kGolden.c_str(), "--input", in.c_str(),
            "--output", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  char buf[4096];
  for (;;) {
    pollfd p{master, POLLIN, 0};
    if (::poll(&p, 1, 60000) <= 0) break;
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the child has exited
    run.tty.append(buf, std::size_t(n));
  }
  int status = 0;
  rusage usage{};
  if (::wait4(pid, &status, 0, &usage) == pid && WIFEXITED(status))
    run.status = WEXITSTATUS(status);
  run.max_rss_kib = usage.ru_maxrss;
  ::close(master);
  return run;
}

// ~40 MB through apply: memory stays at the buffers, and on a terminal a progress bar is drawn.
TEST_F(CalibrationCli, ApplyOfALargeFileUsesConstantMemoryAndDrawsProgressOnATty) {
  const std::string small = writeRecording("small.csv", 1000);
  const std::string large = writeRecording("large.csv", 1'600'000);
  ASSERT_GT(fs::file_size(large), 33'554'432u);  // above the progress-bar threshold (32 MiB)
  const PtyRun s = applyOnPty(small, path("small_out.csv"));
  const PtyRun l = applyOnPty(large, path("large_out.csv"));
  ASSERT_EQ(s.status, 0) << s.tty;
  ASSERT_EQ(l.status, 0) << l.tty;
  EXPECT_EQ(s.tty.find("\r["), std::string::npos) << s.tty;  // small: no bar
  EXPECT_NE(l.tty.find("\r["), std::string::npos) << l.tty;  // large: the bar, redrawn in place
  EXPECT_NE(l.tty.find(" %  "), std::string::npos) << l.tty;
  EXPECT_NE(l.tty.find("1600000 samples"), std::string::npos) << l.tty;
  // Resident memory does not grow with the file: 40 MB in, 60+ MB out, same peak as 1000 rows
  // (within a few MiB of allocator noise; this holds under the sanitizers too).
  EXPECT_LT(l.max_rss_kib - s.max_rss_kib, 8 * 1024)
      << "max RSS " << l.max_rss_kib << " KiB for the large file, " << s.max_rss_kib
      << " KiB for the small one";
  EXPECT_GT(fs::file_size(path("large_out.csv")), fs::file_size(large));
}

TEST_F(CalibrationCli, NoProgressBarWhenStderrIsNotATerminal) {
  const std::string in = writeRecording("rec.csv", 1000);
  const auto r = icocal("apply --cal " + kGolden + " --input " + in + " --output " + path("o.csv"));
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
}

TEST_F(CalibrationCli, InfoValidatesAndSummarises) {
  auto r = icocal("info " + kGolden);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("valid icocal-calibration version 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ADXL345 wrist \"left\""), std::string::npos);
  EXPECT_NE(r.out.find("VID:PID 0483:5750"), std::string::npos);
  EXPECT_NE(r.out.find("Oz  =   120.400 ± 0.250 mg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("D-efficiency 99.87 %"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Gravity     9.81910 m/s² (WGS-84 normal gravity at latitude 60.0000°, "
                       "altitude 0 m); output in units of local g"),
            std::string::npos)
      << r.out;
  std::string text = slurp(kGolden);
  const std::size_t at = text.find("[1.0123, 0.0021, -0.0012]");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 25, "[1.0123, 0.0031, -0.0012]");  // S no longer symmetric
  std::ofstream(path("asym.icocal.json")) << text;
  r = icocal("info " + path("asym.icocal.json"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("invalid"), std::string::npos);
  EXPECT_NE(r.err.find("'S' is not symmetric"), std::string::npos) << r.err;
}

// `info` always says which gravity a file used: recorded, not set, or (older files) not
// recorded at all; the report has the same line.
TEST_F(CalibrationCli, InfoSaysTheGravityOfEveryFile) {
  const std::string golden = slurp(kGolden);
  const std::size_t from = golden.find("  \"gravity\": {");
  const std::size_t to = golden.find("  \"parameters\"");
  ASSERT_NE(from, std::string::npos);
  ASSERT_NE(to, std::string::npos);
  std::string old_file = golden;
  old_file.erase(from, to - from);  // a file from before the gravity key
  std::ofstream(path("old.icocal.json")) << old_file;
  auto r = icocal("info " + path("old.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Gravity     not recorded: standard g assumed (9.80665 m/s²"),
            std::string::npos)
      << r.out;
  std::string unset = golden;
  const std::size_t set_at = unset.find("\"set\": true");
  ASSERT_NE(set_at, std::string::npos);
  unset.replace(set_at, 11, "\"set\": false");
  std::ofstream(path("unset.icocal.json")) << unset;
  r = icocal("info " + path("unset.icocal.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Gravity     not set: standard g assumed (9.80665 m/s²); output in units "
                       "of local g"),
            std::string::npos)
      << r.out;
  // The report has the same line, one row.
  r = icocal("report --cal " + path("old.icocal.json") + " --out " + path("old.html"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(path("old.html")).find("<tr><th>Gravity</th><td>not recorded: standard g"),
            std::string::npos);
}

TEST_F(CalibrationCli, ExportWritesHeaderAndObservations) {
  const auto r = icocal("export --cal " + kGolden + " --c-header " + path("cal.h") +
                        " --prefix WRIST --observations " + path("obs.csv"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(path("cal.h")).find("static inline void wrist_apply("), std::string::npos);
  auto obs = RecordingReader::open(path("obs.csv"));
  ASSERT_TRUE(obs.ok()) << obs.error().message;
  Sample s;
  std::size_t n = 0;
  while (obs->next(s)) ++n;
  EXPECT_EQ(n, 12u);
  EXPECT_EQ(icocal("export --cal " + kGolden + " --c-header x.h --prefix bad-name").status, 2);
  EXPECT_EQ(icocal("export --cal " + kGolden).status, 2);
}

// The report in a real browser: it loads without script errors, has its figures, is
// self-contained, and prints to a PDF.
TEST_F(CalibrationCli, ReportLoadsInHeadlessChromiumAndPrintsToPdf) {
  const std::string chromium = ICOCAL_TEST_CHROMIUM;
  ASSERT_FALSE(chromium.empty()) << "chromium not found at configure time: install Debian's "
                                    "chromium package (scripts/setup)";
  const std::string html = path("report.html");
  auto r = icocal("report --cal " + kGolden + " --out " + html +
                  " --operator 'A. Nurse' --asset 'INV-0042' --notes 'left wrist <strap>'");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string page = slurp(html);
  EXPECT_NE(page.find("A. Nurse"), std::string::npos);
  EXPECT_NE(page.find("INV-0042"), std::string::npos);
  EXPECT_NE(page.find("left wrist &lt;strap&gt;"), std::string::npos);  // escaped
  EXPECT_NE(page.find("Signature of the operator"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);  // self-contained
  EXPECT_EQ(page.find(" src="), std::string::npos);
  EXPECT_NE(page.find("ADXL345 wrist &quot;left&quot;"), std::string::npos);
  EXPECT_NE(page.find("2026-12-13T05:30:00Z"), std::string::npos);
  EXPECT_NE(page.find("Verdict: good enough"), std::string::npos);
  EXPECT_NE(page.find("<tr><th>Gravity</th><td>9.81910 m/s² (WGS-84 normal gravity at latitude "
                      "60.0000°, altitude 0 m); output in units of local g</td></tr>"),
            std::string::npos);

  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir=" +
      path("profile") + " ";
  r = sh("timeout 90 " + chromium + flags + "--dump-dom file://" + html);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("data-report-check=\"ok\""), std::string::npos)
      << r.out.substr(0, 300) << "\n"
      << r.err;
  EXPECT_NE(r.out.find("<svg id=\"coverage\""), std::string::npos);
  std::size_t poses = 0;
  for (std::size_t at = 0; (at = r.out.find("class=\"pose\"", at)) != std::string::npos; ++at)
    ++poses;
  EXPECT_GE(poses, 12u);  // each pose at least once (those on the equator on both discs)

  const std::string pdf = path("report.pdf");
  r = sh("timeout 90 " + chromium + flags + "--no-pdf-header-footer --print-to-pdf=" + pdf +
         " file://" + html);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(pdf)) << r.err;
  const std::string bytes = slurp(pdf);
  EXPECT_EQ(bytes.substr(0, 5), "%PDF-");
  EXPECT_GT(bytes.size(), 10000u);
  // Two A4 pages at most (issue 14: it was three, the third nearly empty). Chromium writes
  // one "/Type /Page" dictionary per page (and "/Type /Pages" for the tree).
  std::size_t pages = 0;
  for (std::size_t at = 0; (at = bytes.find("/Type /Page", at)) != std::string::npos; ++at)
    if (bytes.compare(at, 12, "/Type /Pages") != 0) ++pages;
  EXPECT_GE(pages, 1u);
  EXPECT_LE(pages, 2u);
}

TEST_F(CalibrationCli, ReportRefusesAnInvalidFile) {
  std::ofstream(path("bad.icocal.json")) << "{\"format\": \"icocal-calibration\"}";
  const auto r = icocal("report --cal " + path("bad.icocal.json") + " --out " + path("r.html"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("'version' is missing"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("r.html")));
}

}  // namespace
}  // namespace icocal
