// `icocal fit`: calibrate from a table of averaged static poses.
#include <cmath>
#include <cstdio>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include "app/commands.hpp"

#include "app/verdict_options.hpp"
#include "core/files/autocal_run.hpp"
#include "core/files/fit_json.hpp"
#include "core/files/recording.hpp"
#include "core/model/fit.hpp"

namespace icocal::cli {
namespace {

struct FitArgs {
  std::string input;
  double scale = 1.0;
  std::string method = "geometric";
  bool json = false;
  bool temperature = false;  ///< fit A = S (V + O + K (T − T0)) to window means
  std::string columns;       ///< X,Y,Z[,T] column names when the header differs
  VerdictArgs verdict;
};

// --- `fit --temperature`: a table of window means (GGIR's spheredata, actipy's, or ours) -----

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(field);
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  out.push_back(field);
  for (std::string& f : out) {
    const auto a = f.find_first_not_of(" \t"), b = f.find_last_not_of(" \t");
    f = a == std::string::npos ? std::string() : f.substr(a, b - a + 1);
  }
  return out;
}

/// Reads window means: columns x,y,z (or meanx,meany,meanz) and temperature (or temp), or the
/// names --columns gives; sdx,sdy,sdz when present. Rows that do not parse are counted.
Result<std::vector<StillEpoch>> readWindowTable(const std::string& path, const std::string& columns,
                                                double scale, std::size_t& bad_rows) {
  std::ifstream in(path);
  if (!in) return Error{"cannot open " + path};
  std::string line;
  while (std::getline(in, line) && (line.empty() || line[0] == '#')) {
  }
  std::vector<std::string> header = splitCsv(line);
  for (std::string& h : header) h = lower(h);
  const auto find = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == n) return static_cast<int>(i);
    return -1;
  };
  int col[4] = {find({"x", "meanx", "mean_x"}), find({"y", "meany", "mean_y"}),
                find({"z", "meanz", "mean_z"}), find({"temperature", "temp", "t_c"})};
  if (!columns.empty()) {
    const std::vector<std::string> names = splitCsv(columns);
    if (names.size() != 3 && names.size() != 4)
      return Error{"--columns takes X,Y,Z or X,Y,Z,T (column names of " + path + ")"};
    for (std::size_t k = 0; k < names.size(); ++k) {
      const std::string want = lower(names[k]);
      const auto it = std::find(header.begin(), header.end(), want);
      if (it == header.end())
        return Error{path + " has no column '" + names[k] + "' (its header: " + line + ")"};
      col[k] = static_cast<int>(it - header.begin());
    }
    if (names.size() == 3) col[3] = -1;
  }
  for (int k = 0; k < 3; ++k)
    if (col[k] < 0)
      return Error{path + " has no x, y and z columns (header: " + line +
                   "); name them with --columns X,Y,Z,T"};
  const int sd[3] = {find({"sdx", "sd_x"}), find({"sdy", "sd_y"}), find({"sdz", "sd_z"})};
  std::vector<StillEpoch> out;
  std::uint32_t row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = splitCsv(line);
    const auto value = [&](int c, double& v) {
      if (c < 0 || c >= static_cast<int>(f.size())) return false;
      std::istringstream ss(f[static_cast<std::size_t>(c)]);
      ss.imbue(std::locale::classic());
      return static_cast<bool>(ss >> v);
    };
    StillEpoch e;
    double v[3];
    if (!value(col[0], v[0]) || !value(col[1], v[1]) || !value(col[2], v[2])) {
      ++bad_rows;
      continue;
    }
    e.mean = Vec3(v[0], v[1], v[2]) / scale;
    double t = NAN;
    if (col[3] >= 0 && !value(col[3], t)) t = NAN;
    e.temperature = t;
    for (int k = 0; k < 3; ++k) {
      double s = 0;
      e.sd(k) = sd[k] >= 0 && value(sd[k], s) ? s / scale : 0.0;
    }
    e.run = ++row;
    out.push_back(e);
  }
  return out;
}

int runTemperatureFit(const FitArgs& args) {
  std::size_t bad = 0;
  auto epochs = readWindowTable(args.input, args.columns, args.scale, bad);
  if (!epochs) {
    std::fprintf(stderr, "icocal fit: %s\n", epochs.error().message.c_str());
    return 1;
  }
  AutocalReport report;
  report.input = args.input;
  report.epochs = std::move(*epochs);
  AutocalRunOptions options;
  options.fit.temperature = args.temperature ? TemperatureMode::kAuto : TemperatureMode::kOff;
  judgeAutocalibration(report, options);
  if (!report.fit) {
    std::fprintf(stderr, "icocal fit: cannot calibrate from %s: %s\n", args.input.c_str(),
                 report.fit_error.c_str());
    return 1;
  }
  const AutocalFit& f = *report.fit;
  if (args.json) {
    auto j = autocalReportToJson(report);
    j["malformed_rows"] = bad;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  const Params12 p = f.calibration.toParams();
  std::printf("Calibration A = S (V + O%s), %s, robust geometric fit of %zu windows\n",
              f.calibration.uses_temperature ? " + K (T − T0)" : "", f.model.c_str(), f.epochs);
  for (int k = 0; k < kTemperatureParameterCount; ++k) {
    if (f.isHeld(k)) continue;
    if (k < 6)
      std::printf("  %-3s = %10.6f ± %.6f\n", kTemperatureParameterNames[k], p(k),
                  f.standard_errors(k));
    else if (k < 9)
      std::printf("  %-3s = %9.3f ± %.3f mg\n", kTemperatureParameterNames[k], 1000 * p(k),
                  1000 * f.standard_errors(k));
    else
      std::printf("  %-3s = %9.4f ± %.4f mg/°C\n", kTemperatureParameterNames[k], 1000 * p(k),
                  1000 * f.standard_errors(k));
  }
  std::printf("  %s\n", f.temperature_reason.c_str());
  std::printf("calibration error         %.2f mg → %.2f mg (mean |(|a| − 1 g)|)\n",
              f.error_before_mg, f.error_after_mg);
  std::printf("D-efficiency (posterior)  %.2f %%\n", 100 * f.design.d_efficiency);
  std::printf("G-efficiency              %.2f %%\n", 100 * f.design.g_efficiency);
  std::printf(
      "robust loss               Huber (c = %.1f), %zu windows down-weighted, %zu rejected\n",
      AutocalOptions{}.huber_c, f.downweighted, f.rejected);
  if (bad) std::printf("rejected rows             %zu\n", bad);
  return 0;
}

void printFit(const FitResult& fit, double fallback_sigma_g) {
  const Params p = fit.calibration.toParams();
  const Params& se = fit.standard_errors;
  std::printf("Calibration A = S (V + O), %s fit of %zu poses (%d iterations)\n",
              std::string(toString(fit.method)).c_str(), fit.observations, fit.iterations);
  std::printf("\nS (dimensionless)                      ± standard error\n");
  for (int i = 0; i < 3; ++i) {
    std::printf("  ");
    for (int k = 0; k < 3; ++k) std::printf(" %10.6f", fit.calibration.S(i, k));
    std::printf("\n");
  }
  for (int i = 0; i < 6; ++i) {
    if (fit.held[i])
      std::printf("  %-3s = %10.6f   held (not calibrated)\n", kParameterNames[i], p(i));
    else
      std::printf("  %-3s = %10.6f ± %.6f\n", kParameterNames[i], p(i), se(i));
  }
  std::printf("\nO (mg)\n");
  for (int i = 6; i < 9; ++i)
    std::printf("  %-3s = %9.3f ± %.3f mg\n", kParameterNames[i], 1000 * p(i), 1000 * se(i));
  std::printf("\nD-efficiency (posterior)  %.2f %%\n", 100 * fit.design.d_efficiency);
  std::printf("G-efficiency              %.2f %%\n", 100 * fit.design.g_efficiency);
  std::printf("MSE of |a| − 1 g          %.3e g² → %.3e g²\n", fit.mse_before_g2, fit.mse_after_g2);
  std::printf("RMS of |a| − 1 g          %.2f mg → %.2f mg\n", 1000 * std::sqrt(fit.mse_before_g2),
              1000 * std::sqrt(fit.mse_after_g2));
  std::printf("calibration error         %.2f mg → %.2f mg (mean |(|a| − 1 g)|)\n",
              fit.error_before_mg, fit.error_after_mg);
  if (fit.dof > 0 && fit.noise_from_residuals)
    std::printf("pose noise                %.2f mg per axis, estimated from the scatter (%d dof)\n",
                1000 * fallback_sigma_g * std::sqrt(fit.covariance_scale), fit.dof);
  else if (fit.dof > 0)
    std::printf("χ²/dof                    %.2f (%d dof; standard errors scaled by %.2f)\n",
                fit.chi2 / fit.dof, fit.dof, std::sqrt(fit.covariance_scale));
  if (fit.rejected) std::printf("rejected rows             %zu\n", fit.rejected);
  for (const std::string& w : fit.warnings) std::printf("\nwarning: %s\n", w.c_str());
}

int runFit(const FitArgs& args) {
  if (args.temperature || !args.columns.empty()) return runTemperatureFit(args);
  const auto method = parseFitMethod(args.method);
  if (!method) {
    std::fprintf(stderr, "icocal fit: unknown method '%s' (use geometric, closed or recursive)\n",
                 args.method.c_str());
    return 2;
  }
  if (!(args.scale > 0) || !std::isfinite(args.scale)) {
    std::fprintf(stderr, "icocal fit: --scale must be a positive number of input units per g\n");
    return 2;
  }
  auto reader = RecordingReader::open(args.input);
  if (!reader) {
    std::fprintf(stderr, "icocal fit: %s\n", reader.error().message.c_str());
    return 1;
  }
  std::vector<Observation> poses;
  Sample s;
  while (reader->next(s)) {
    Observation o;
    o.mean = Vec3(s.axes[0], s.axes[1], s.axes[2]) / args.scale;
    o.temperature = s.temperature;
    poses.push_back(o);
  }
  if (reader->readError()) {
    std::fprintf(stderr, "icocal fit: %s\n", reader->readError()->message.c_str());
    return 1;
  }
  for (const MalformedRow& row : reader->malformedRows())
    std::fprintf(stderr, "icocal fit: %s:%zu rejected: %s\n", args.input.c_str(), row.line,
                 row.reason.c_str());

  FitOptions options;
  options.method = *method;
  auto gravity = applyVerdictOptions(args.verdict, options);
  if (!gravity) {
    std::fprintf(stderr, "icocal fit: %s\n", gravity.error().message.c_str());
    return 2;
  }
  auto fit = fitCalibration(poses, options);
  if (!fit) {
    std::fprintf(stderr, "icocal fit: cannot calibrate from %s: %s\n", args.input.c_str(),
                 fit.error().message.c_str());
    return 1;
  }
  fit->rejected += reader->malformedCount();
  std::vector<Observation> usable;
  for (const Observation& o : poses)
    if (o.mean.allFinite()) usable.push_back(o);
  const PosesVerdict verdict =
      judgePoses(usable, *fit, 1000.0 * std::sqrt(fit->mse_after_g2), options, VerdictThresholds{});
  if (args.json) {
    nlohmann::json j = fitResultToJson(*fit);
    addVerdictJson(j, verdict, *gravity);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    printFit(*fit, options.fallback_sigma_g);
    printVerdict(*fit, verdict, *gravity);
  }
  return 0;
}

}  // namespace

void addFitCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<FitArgs>();
  auto* cmd = cli.add_subcommand("fit",
                                 "Calibrate from averaged static poses (one per row, "
                                 "header x,y,z)");
  cmd->add_option("--input,-i", args->input, "CSV of poses, header x,y,z")->required();
  cmd->add_option("--scale", args->scale, "Input units per g (default 1: input in g)");
  cmd->add_option("--method", args->method, "geometric (default), closed or recursive");
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_flag("--temperature", args->temperature,
                "Window means with a temperature column: fit A = S (V + O + K (T − T0)) "
                "robustly, as `autocal` does");
  cmd->add_option(
      "--columns", args->columns,
      "Column names X,Y,Z[,T] when the header differs (e.g. meanx,meany,meanz,temperature)");
  addVerdictOptions(cmd, args->verdict);
  cmd->callback([&run, args] { run = [args] { return runFit(*args); }; });
}

}  // namespace icocal::cli
