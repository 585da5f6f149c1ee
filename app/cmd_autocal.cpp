// `icocal autocal`: free-living autocalibration of one recording or a cohort (docs/autocal.md).
#include <sys/stat.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "app/commands.hpp"
#include "core/files/autocal_run.hpp"
#include "core/files/calibration_file.hpp"

namespace icocal::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

/// Exit statuses (docs/autocal.md): 0 every verdict passed, 1 a file could not be read or
/// written, 2 bad options, 3 a verdict failed (nothing written for it unless --force).
constexpr int kExitOk = 0, kExitError = 1, kExitUsage = 2, kExitVerdict = 3;

// The fit's options (AutocalFlags, shared with the Python module) and the command's own.
struct AutocalArgs : AutocalFlags {
  std::vector<std::string> inputs;
  bool json = false;
  std::string out, out_dir, summary;
  int jobs = 1;
  bool force = false;
};

void printReport(const AutocalReport& r, const Json& j) {
  const EpochCounts& c = r.counts;
  std::printf("Recording %s: %llu samples, %.1f Hz, %.1f h scanned in %g s epochs\n",
              r.input.c_str(), static_cast<unsigned long long>(c.samples), r.rate_hz,
              c.hours(r.epoch_s), r.epoch_s);
  std::printf(
      "  still epochs %zu; left out: %llu moving, %llu idle (SD ≈ 0), %llu non-wear (identical "
      "means), %llu clipped, %llu incomplete\n",
      r.epochs.size(), static_cast<unsigned long long>(c.moving),
      static_cast<unsigned long long>(c.idle), static_cast<unsigned long long>(c.non_wear),
      static_cast<unsigned long long>(c.clipped), static_cast<unsigned long long>(c.incomplete));
  if (!r.epochs.empty())
    std::printf("  sphere %s: x %.2f…%.2f g, y %.2f…%.2f g, z %.2f…%.2f g\n",
                r.sphere_covered ? "covered" : "NOT covered", r.coverage.min(0), r.coverage.max(0),
                r.coverage.min(1), r.coverage.max(1), r.coverage.min(2), r.coverage.max(2));
  if (r.fit) {
    const AutocalFit& f = *r.fit;
    const Params12 p = f.calibration.toParams();
    std::printf(
        "\nA = S (V + O%s), %s, robust fit of %zu epochs (%zu down-weighted, %zu rejected)\n",
        f.calibration.uses_temperature ? " + K (T − T0)" : "", f.model.c_str(), f.epochs,
        f.downweighted, f.rejected);
    for (int k = 0; k < kTemperatureParameterCount; ++k) {
      const bool held = f.isHeld(k);
      if (k < 6)
        std::printf("  %-3s = %10.6f %s\n", kTemperatureParameterNames[k], p(k),
                    held ? "(held)" : ("± " + std::to_string(f.standard_errors(k))).c_str());
      else if (k < 9)
        std::printf(
            "  %-3s = %9.3f mg %s\n", kTemperatureParameterNames[k], 1000 * p(k),
            held ? "(held)" : ("± " + std::to_string(1000 * f.standard_errors(k)) + " mg").c_str());
      else if (!held)
        std::printf("  %-3s = %9.4f mg/°C ± %.4f mg/°C\n", kTemperatureParameterNames[k],
                    1000 * p(k), 1000 * f.standard_errors(k));
    }
    std::printf("  %s\n", f.temperature_reason.c_str());
    std::printf("  calibration error  %.2f mg → %.2f mg (mean |(|a| − 1 g)|, GGIR's cal.error)\n",
                f.error_before_mg, f.error_after_mg);
    std::printf("  D-efficiency (posterior) %.1f %%, G-efficiency %.1f %%\n",
                100 * f.design.d_efficiency, 100 * f.design.g_efficiency);
  } else {
    std::printf("\nNo fit: %s\n", r.fit_error.c_str());
  }
  const auto& targets = j["suggested_targets"];
  if (r.top_up.to_reach && *r.top_up.to_reach == 0) {
    std::printf("  desk top-up: none needed (D-efficiency ≥ 90 %%)\n");
  } else if (!targets.empty()) {
    std::printf("  desk top-up: targets");
    for (const auto& t : targets) std::printf(" %d", t.get<int>());
    if (r.top_up.to_reach)
      std::printf(" (%d poses reach %.0f %% D-efficiency)\n", *r.top_up.to_reach,
                  100 * r.top_up.d_after[static_cast<std::size_t>(*r.top_up.to_reach - 1)]);
    else
      std::printf(" (36 poses, three desk tours, do not reach 90 %%)\n");
  }
  std::printf("\nVerdict: %s\n", r.verdict.good_enough ? "good enough" : "NOT calibrated");
  for (const std::string& why : r.verdict.reasons) std::printf("  - %s\n", why.c_str());
  std::printf("  (%.2f s)\n", r.seconds);
}

/// Writes the calibration file when the verdict passed (or --force, marked failed).
/// Returns a message saying what happened.
Result<std::string> writeCalibration(const AutocalReport& r, const std::string& path, bool force) {
  if (!r.verdict.good_enough && !force)
    return std::string(
        "no calibration written (the verdict failed; --force writes it marked failed)");
  if (!r.fit)  // --force cannot write what was never fitted: a verdict, not an I/O error
    return std::string("no calibration written: there is no fit to write (" + r.fit_error + ")");
  auto file = autocalCalibrationFile(r);
  if (!file) return file.error();
  if (auto st = writeCalibrationFile(path, *file); !st) return st.error();
  return std::string(r.verdict.good_enough ? "wrote " : "wrote (marked failed) ") + path;
}

int runSingle(const AutocalArgs& a, const AutocalRunOptions& o) {
  auto report = autocalibrateRecording(a.inputs[0], o);
  if (!report) {
    std::fprintf(stderr, "icocal autocal: %s\n", report.error().message.c_str());
    return kExitError;
  }
  Json j = autocalReportToJson(*report);
  int status = report->verdict.good_enough ? kExitOk : kExitVerdict;
  std::string written;
  if (!a.out.empty()) {
    auto w = writeCalibration(*report, a.out, a.force);
    if (!w) {
      std::fprintf(stderr, "icocal autocal: %s\n", w.error().message.c_str());
      return kExitError;
    }
    written = *w;
  }
  j["written"] = written.rfind("wrote", 0) == 0 ? Json(a.out) : Json(nullptr);
  if (a.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    printReport(*report, j);
    if (!written.empty()) std::printf("\n%s\n", written.c_str());
  }
  return status;
}

std::string stem(const std::string& input) {
  std::string name = fs::path(input).filename().string();
  const auto dot = name.find('.');
  if (dot != std::string::npos && dot > 0) name.resize(dot);
  return name;
}

bool newer(const fs::path& output, const fs::path& input) {
  std::error_code e1, e2;
  const auto to = fs::last_write_time(output, e1), ti = fs::last_write_time(input, e2);
  return !e1 && !e2 && to >= ti;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string num(const Json& j) {
  if (!j.is_number()) return "";
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s.precision(10);
  s << j.get<double>();
  return s.str();
}

std::string summaryRow(const Json& j) {
  std::vector<std::string> f;
  f.push_back(csvField(j.value("file", "")));
  f.push_back(csvField(j.value("format", "")));
  f.push_back(csvField(j.value("device", "")));
  f.push_back(csvField(j.value("serial", "")));
  f.push_back(num(j["start"]));
  f.push_back(num(j["hours_used"]));
  f.push_back(num(j["windows"]));
  f.push_back(num(j["error_before_mg"]));
  f.push_back(num(j["error_after_mg"]));
  const Json& S = j["S"];
  for (auto [r, c] : {std::pair{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}})
    f.push_back(S.is_array() ? num(S[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)])
                             : "");
  for (const char* key : {"O", "temperature_coefficients"})
    for (std::size_t k = 0; k < 3; ++k) f.push_back(j[key].is_array() ? num(j[key][k]) : "");
  f.push_back(num(j["d_efficiency"]));
  const Json& v = j["verdict"];
  f.push_back(v.value("good_enough", false) ? "good enough" : "not calibrated");
  f.push_back(csvField(v.value("qc_message", "")));
  std::string row;
  for (std::size_t i = 0; i < f.size(); ++i) row += (i ? "," : "") + f[i];
  return row;
}

int runCohort(const AutocalArgs& a, const AutocalRunOptions& o) {
  if (a.out_dir.empty()) {
    std::fprintf(stderr, "icocal autocal: several inputs need --out-dir DIR for their results\n");
    return kExitUsage;
  }
  if (!a.out.empty()) {
    std::fprintf(stderr,
                 "icocal autocal: --out names one file; with --out-dir each input gets "
                 "DIR/NAME.icocal.json\n");
    return kExitUsage;
  }
  std::map<std::string, std::string> seen;
  for (const std::string& in : a.inputs) {
    auto [it, fresh] = seen.emplace(stem(in), in);
    if (!fresh) {
      std::fprintf(stderr,
                   "icocal autocal: %s and %s would both write %s.*: rename one or run them "
                   "with different --out-dir\n",
                   it->second.c_str(), in.c_str(), it->first.c_str());
      return kExitUsage;
    }
  }
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "icocal autocal: cannot create %s: %s\n", a.out_dir.c_str(),
                 ec.message().c_str());
    return kExitError;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<int> worst{kExitOk};
  std::mutex print;
  const auto raise = [&](int status) {
    int cur = worst.load();
    // Severity: usage/error (1) outranks a failed verdict (3) outranks ok (0).
    const auto rank = [](int s) { return s == kExitError ? 2 : s == kExitVerdict ? 1 : 0; };
    while (rank(status) > rank(cur) && !worst.compare_exchange_weak(cur, status)) {
    }
  };
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < a.inputs.size();) {
      const std::string& in = a.inputs[i];
      const fs::path base = fs::path(a.out_dir) / stem(in);
      const fs::path report_path = base.string() + ".autocal.json";
      const fs::path cal_path = base.string() + ".icocal.json";
      if (newer(report_path, in)) {
        std::ifstream f(report_path);
        Json j = Json::parse(f, nullptr, false);
        const bool good = !j.is_discarded() && j["verdict"].value("good_enough", false);
        if (!j.is_discarded()) {
          raise(good ? kExitOk : kExitVerdict);
          std::lock_guard lock(print);
          std::printf("%s: skipped (results in %s are newer)\n", in.c_str(),
                      report_path.string().c_str());
          continue;
        }
      }
      auto report = autocalibrateRecording(in, o);
      if (!report) {
        raise(kExitError);
        std::lock_guard lock(print);
        std::fprintf(stderr, "icocal autocal: %s\n", report.error().message.c_str());
        continue;
      }
      auto written = writeCalibration(*report, cal_path.string(), a.force);
      Json j = autocalReportToJson(*report);
      j["written"] =
          written && written->rfind("wrote", 0) == 0 ? Json(cal_path.string()) : Json(nullptr);
      // The report last: its presence (newer than the input) marks the input done.
      auto st = writeTextFileAtomically(report_path.string(), j.dump(2) + "\n");
      raise(!written || !st ? kExitError : report->verdict.good_enough ? kExitOk : kExitVerdict);
      std::lock_guard lock(print);
      if (!written) std::fprintf(stderr, "icocal autocal: %s\n", written.error().message.c_str());
      if (!st) std::fprintf(stderr, "icocal autocal: %s\n", st.error().message.c_str());
      const Json& after = j["error_after_mg"];
      std::printf("%s: %s, %zu windows, %.2f → %s mg, %.2f s; %s\n", in.c_str(),
                  report->verdict.good_enough ? "good enough" : "NOT calibrated",
                  report->epochs.size(),
                  j["error_before_mg"].is_number() ? j["error_before_mg"].get<double>() : 0.0,
                  after.is_number() ? num(after).substr(0, 5).c_str() : "–", report->seconds,
                  written ? written->c_str() : "not written");
    }
  };
  const int jobs = std::max(1, std::min<int>(a.jobs, static_cast<int>(a.inputs.size())));
  std::vector<std::thread> pool;
  for (int k = 1; k < jobs; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();

  if (!a.summary.empty()) {
    std::string csv =
        "file,format,device,serial,start,hours,windows,error_before_mg,error_after_mg,Sxx,Sxy,Sxz,"
        "Syy,Syz,Szz,Ox,Oy,Oz,Kx,Ky,Kz,d_efficiency,verdict,qc_message\n";
    for (const std::string& in : a.inputs) {
      std::ifstream f(fs::path(a.out_dir) / (stem(in) + ".autocal.json"));
      const Json j = Json::parse(f, nullptr, false);
      if (j.is_discarded()) {
        csv += csvField(in) + ",,,,,,,,,,,,,,,,,,,,,,error,could not be read\n";
        continue;
      }
      csv += summaryRow(j) + "\n";
    }
    if (auto st = writeTextFileAtomically(a.summary, csv); !st) {
      std::fprintf(stderr, "icocal autocal: %s\n", st.error().message.c_str());
      return kExitError;
    }
    std::printf("summary: %s (%zu files)\n", a.summary.c_str(), a.inputs.size());
  }
  return worst.load();
}

int runAutocal(AutocalArgs a) {
  if (a.inputs.empty()) {
    std::fprintf(stderr, "icocal autocal: give a recording (--input FILE, or FILE…)\n");
    return kExitUsage;
  }
  if (a.jobs < 1) {
    std::fprintf(stderr, "icocal autocal: --jobs must be at least 1\n");
    return kExitUsage;
  }
  auto o = autocalRunOptions(a);
  if (!o) {
    std::fprintf(stderr, "icocal autocal: %s\n", o.error().message.c_str());
    return kExitUsage;
  }
  if (a.inputs.size() == 1 && a.out_dir.empty()) return runSingle(a, *o);
  return runCohort(a, *o);
}

}  // namespace

void addAutocalCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<AutocalArgs>();
  auto* cmd = cli.add_subcommand(
      "autocal",
      "Free-living autocalibration: calibrate from the still epochs of days of wear, with the "
      "temperature term, the posterior D-efficiency of the data and the desk poses that would "
      "complete it");
  cmd->add_option("--input,-i,inputs", args->inputs, "Recording(s); several need --out-dir");
  cmd->add_flag("--json", args->json, "Print JSON (one recording)");
  cmd->add_option("--out,-o", args->out,
                  "Write the calibration file (*.icocal.json) when the verdict passes");
  cmd->add_option("--out-dir", args->out_dir,
                  "Cohort: DIR/NAME.icocal.json and DIR/NAME.autocal.json per input; inputs "
                  "whose results are newer are skipped (resumable)");
  cmd->add_option("--summary", args->summary, "Cohort: a CSV with one row per input");
  cmd->add_option("--jobs,-j", args->jobs, "Cohort: recordings processed at once (default 1)");
  cmd->add_option("--temperature", args->temperature,
                  "auto (default: when it varies ≥ 1 °C), on or off");
  cmd->add_option("--epoch", args->epoch_s, "Epoch length in s (default 10, as GGIR and actipy)");
  cmd->add_option("--max-sd", args->max_sd_mg,
                  "Still when every axis SD is below this, mg (default 13 as GGIR; actipy 15)");
  cmd->add_option("--model", args->model,
                  "auto (default: symmetric-9, holding the cross-axis terms the epochs do not "
                  "determine, as calibrate does), symmetric-9 or offset-scale-6");
  cmd->add_option("--gravity", args->gravity,
                  "Local gravity in m/s²: output in standard g (default: in local g)");
  cmd->add_option("--scale", args->scale, "Text recordings: input units per g (default 1)");
  cmd->add_option("--zero", args->zero, "Text recordings: zero-g reading in input units")
      ->expected(1, 3);
  cmd->add_option("--range", args->range_g,
                  "Full-scale range in g: epochs reaching it are clipped");
  cmd->add_flag("--force", args->force,
                "Write the calibration file even when the verdict fails (marked failed)");
  cmd->callback([&run, args] { run = [args] { return runAutocal(*args); }; });
}

}  // namespace icocal::cli
