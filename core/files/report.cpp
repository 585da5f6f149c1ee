#include "core/files/report.hpp"

#include <algorithm>
#include <cmath>

#include "core/files/report_figures.hpp"
#include "core/model/design.hpp"

namespace icocal {

using report::coverageSvg;
using report::esc;
using report::format;
using report::residualRmsMg;
using report::residualSvg;
using report::targetLabel;

Verdict judgeCalibration(const CalibrationFile& file, const VerdictThresholds& th) {
  const FitJudgement j = judgeFit(file.fit, residualRmsMg(file.fit), th);
  Verdict v;
  v.good_enough = j.fails.empty();
  v.reasons = v.good_enough ? j.passes : j.fails;
  for (const std::string& w : file.fit.warnings) v.reasons.push_back("Note: " + w);
  return v;
}

namespace {

void row(std::string& h, const std::string& k, const std::string& v) {
  h += "<tr><th>" + k + "</th><td>" + v + "</td></tr>\n";
}

std::string pageHead(const CalibrationFile& f) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<title>Accelerometer calibration: " + esc(f.sensor.name) + ", " + esc(f.created) +
       "</title>\n";
  h += R"(<style>
@page { size: A4; margin: 10mm; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Arial, Helvetica, sans-serif; font-size: 9pt; color: #111;
       max-width: 190mm; margin: 0 auto; padding: 8px; -webkit-print-color-adjust: exact;
       print-color-adjust: exact; }
h1 { font-size: 17pt; margin: 0 0 2px 0; }
h2 { font-size: 11pt; margin: 8px 0 4px 0; border-bottom: 1px solid #999; }
.sub { color: #444; margin: 0 0 8px 0; }
table { border-collapse: collapse; width: 100%; }
th, td { text-align: left; padding: 2px 6px; border-bottom: 1px solid #ddd; vertical-align: top; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.verdict { border: 2px solid; padding: 6px 10px; margin: 8px 0; }
.verdict.good { border-color: #1a7f37; background: #eaf6ec; }
.verdict.bad { border-color: #c62828; background: #fbeaea; }
.verdict h2 { border: none; margin: 0 0 4px 0; }
.verdict ul { margin: 0; padding-left: 18px; }
.figures { display: flex; flex-wrap: wrap; gap: 10px; }
.figure { flex: 1 1 90mm; page-break-inside: avoid; break-inside: avoid; }
.figure svg { width: 100%; height: auto; max-height: 62mm; }
.legend span { display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 10px; }
.small { font-size: 9pt; color: #444; }
section { page-break-inside: avoid; break-inside: avoid; }
.record td { height: 7mm; }
.blank { border-bottom: 1px solid #777; display: inline-block; min-width: 100%; }
.signature { display: flex; gap: 12mm; margin-top: 12mm; }
.signature div { flex: 1; border-top: 1px solid #111; padding-top: 2px; font-size: 9pt; }
footer { margin-top: 14px; font-size: 8.5pt; color: #555; }
</style>
</head>
)";
  return h;
}

std::string headerHtml(const CalibrationFile& f, const std::string& source_name) {
  const SensorIdentity& id = f.sensor;
  std::string h;
  h += "<body data-report-check=\"pending\">\n";
  h += "<header>\n<h1>Accelerometer calibration report</h1>\n";
  h += "<p class=\"sub\">" + esc(id.name) + " &middot; calibrated " + esc(f.created) +
       " (UTC) &middot; icocal " + esc(f.software_version);
  if (!source_name.empty()) h += " &middot; file " + esc(source_name);
  h += "</p>\n</header>\n";

  return h;
}

std::string verdictHtml(const Verdict& verdict) {
  std::string h;
  h += std::string("<section id=\"verdict\" class=\"verdict ") +
       (verdict.good_enough ? "good" : "bad") + "\">\n<h2>Verdict: " +
       (verdict.good_enough ? "good enough to use"
                            : "not good enough &mdash; repeat the calibration") +
       "</h2>\n<ul>\n";
  for (const std::string& reason : verdict.reasons) h += "<li>" + esc(reason) + "</li>\n";
  h += "</ul>\n</section>\n";

  return h;
}

std::string deviceHtml(const CalibrationFile& f) {
  const SensorIdentity& id = f.sensor;
  std::string h;
  h += "<section id=\"device\">\n<h2>Device</h2>\n<table>\n";
  row(h, "Name", esc(id.name));
  row(h, "Connection",
      esc(id.transport) + format(", VID:PID %04x:%04x", unsigned(id.vid), unsigned(id.pid)));
  row(h, "Serial number", id.serial.empty() ? "(none reported)" : esc(id.serial));
  row(h, "Profile", id.profile.empty() ? "(none)" : esc(id.profile));
  row(h, "Raw units",
      esc(id.units) +
          format(", nominal %g per g, zero (%g, %g, %g)", id.input.sensitivity, id.input.zero(0),
                 id.input.zero(1), id.input.zero(2)) +
          (std::isfinite(id.input.range_g) ? format(", range &plusmn;%g g", id.input.range_g)
                                           : std::string()) +
          format(", %g Hz", id.rate_hz));
  row(h, "Calibrated", esc(f.created) + " (UTC)");
  row(h, "Gravity", esc(gravityText(f)));
  h += "</table>\n</section>\n";

  return h;
}

std::string parametersHtml(const CalibrationFile& f) {
  const FitResult& fit = f.fit;
  const Params p = fit.calibration.toParams();
  std::string h;
  h += "<section id=\"parameters\">\n<h2>Calibration parameters</h2>\n";
  h += "<p class=\"small\">These numbers correct each reading: how much each axis over- or "
       "under-reads (sensitivity), how much it picks up of the others (cross-axis) and its zero "
       "error (offset, in mg = thousandths of g). &plusmn; is one standard error: the true value "
       "lies within it about two times in three. Model (Ye &amp; Su 2015, eq. 8" +
       std::string(f.temperature ? ", with a temperature term" : "") + "): <b>a = S (v + O" +
       (f.temperature ? " + K (T &minus; T0)" : "") +
       ")</b>, v the reading in g from the nominal sensitivity and zero" +
       (f.temperature ? ", T the sensor's temperature" : "") + " (" + esc(fit.model) + ", " +
       esc(std::string(toString(fit.method))) +
       format(" fit of %zu %s", fit.observations, f.temperature ? "observations" : "poses") +
       (fit.covariance_scale > 1 ? std::string(", errors widened to the scatter of the poses")
                                 : std::string()) +
       ").</p>\n";
  h += "<table>\n<tr><th>Parameter</th><th class=\"num\">Estimate</th><th class=\"num\">"
       "Standard error</th><th>Unit</th><th>Meaning</th></tr>\n";
  const char* meaning[kParameterCount] = {"x sensitivity correction",
                                          "x&ndash;y cross-axis",
                                          "x&ndash;z cross-axis",
                                          "y sensitivity correction",
                                          "y&ndash;z cross-axis",
                                          "z sensitivity correction",
                                          "x offset",
                                          "y offset",
                                          "z offset"};
  for (int k = 0; k < kParameterCount; ++k) {
    const bool offset = k >= 6;
    const bool held = fit.held[std::size_t(k)];
    h += std::string("<tr><td>") + kParameterNames[k] + "</td><td class=\"num\">" +
         (offset ? format("%.3f", 1000 * p(k)) : format("%.6f", p(k))) + "</td><td class=\"num\">" +
         (held     ? std::string("held, not fitted")
          : offset ? "&plusmn; " + format("%.3f", 1000 * fit.standard_errors(k))
                   : "&plusmn; " + format("%.6f", fit.standard_errors(k))) +
         "</td><td>" + (offset ? "mg" : "1 (dimensionless)") + "</td><td>" + meaning[k] +
         "</td></tr>\n";
  }
  if (f.temperature) {
    const TemperatureTerm& t = *f.temperature;
    const char* names[3] = {"Kx", "Ky", "Kz"};
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
      h += std::string("<tr><td>") + names[k] + "</td><td class=\"num\">" +
           format("%.3f", 1000 * t.coefficients_g_per_c(k)) + "</td><td class=\"num\">&plusmn; " +
           format("%.3f", 1000 * t.stderr_g_per_c(k)) + "</td><td>mg/&deg;C</td><td>" + axes[k] +
           " offset change per &deg;C</td></tr>\n";
    h += "<tr><td>T0</td><td class=\"num\">" + format("%.2f", t.reference_c) +
         "</td><td class=\"num\"></td><td>&deg;C</td><td>reference temperature (mean of the "
         "data)</td></tr>\n";
  }
  h += "</table>\n</section>\n";

  return h;
}

std::string qualityHtml(const CalibrationFile& f, const VerdictThresholds& th) {
  const FitResult& fit = f.fit;
  std::string h;
  h += "<section id=\"quality\">\n<h2>Quality</h2>\n<table>\n";
  row(h, "Calibration error (mean |&nbsp;|a| &minus; 1 g&nbsp;|)",
      format("%.2f mg before &rarr; <b>%.2f mg</b> after", fit.error_before_mg,
             fit.error_after_mg));
  row(h, "Mean squared error of |a| &minus; 1 g",
      format("%.2f mg&sup2; before &rarr; %.4f mg&sup2; after (1 mg&sup2; = 10<sup>&minus;6</sup> "
             "g&sup2;)",
             fit.mse_before_g2 * 1e6, fit.mse_after_g2 * 1e6));
  row(h, "Residual RMS over the poses",
      format("%.2f mg (limit %.1f mg)", residualRmsMg(fit), th.max_residual_rms_mg));
  row(h, "How well the poses cover the sphere (D-efficiency)",
      format("%.1f %% of the full 12-pose design (good: 95 %% or more)",
             100 * fit.design.d_efficiency));
  std::size_t covered = 0;
  bool seen[kTargetCount] = {};
  double t_min = INFINITY, t_max = -INFINITY, hold = 0;
  for (const Observation& o : f.observations) {
    if (o.target != kFreePose && !seen[o.target]) seen[o.target] = true, ++covered;
    if (!std::isnan(o.temperature))
      t_min = std::min(t_min, o.temperature), t_max = std::max(t_max, o.temperature);
    hold += o.t_end - o.t_start;
  }
  row(h, "Poses",
      format("%zu (%zu of %d targets)", f.observations.size(), covered, kTargetCount) +
          (fit.rejected ? format(", %zu rejected as invalid", fit.rejected) : std::string()) +
          (f.observations.empty()
               ? std::string()
               : format(", mean hold %.1f s", hold / double(f.observations.size()))));
  if (fit.dof > 0)
    row(h, "Scatter against the model (&chi;&sup2; / degrees of freedom)",
        format("%.2f / %d (about 1 each when the poses agree with the noise)", fit.chi2, fit.dof));
  if (std::isfinite(t_min)) row(h, "Temperature", format("%.1f to %.1f &deg;C", t_min, t_max));
  for (const CalibrationSource& src : f.sources)
    row(h, src.kind == "desk" ? "Source: desk session" : "Source: free-living recording",
        esc(src.input) +
            format(", %zu %s", src.observations, src.kind == "desk" ? "poses" : "still epochs") +
            (src.hours > 0 ? format(", %.1f h", src.hours) : std::string()));
  h += "</table>\n</section>\n";

  return h;
}

std::string figuresHtml(const CalibrationFile& f, const VerdictThresholds& th) {
  std::string h;
  const double limit = th.max_residual_rms_mg;
  h += "<section class=\"figures\" id=\"figures\">\n";
  h += "<div class=\"figure\">\n<h2>Pose coverage on the sphere</h2>\n" + coverageSvg(f, limit);
  h += "<p class=\"small\">Rings: the 12 target directions. Dots: each captured pose's "
       "calibrated direction of gravity. Both halves are seen from above (+z); what lies on "
       "the equator is on the rim of both.</p>\n</div>\n";
  h += "<div class=\"figure\">\n<h2>Residual per pose</h2>\n" + residualSvg(f, limit);
  h += format(
      "<p class=\"small legend\">|a| &minus; 1 g after calibration, by pose."
      "<span style=\"background:#1a7f37\"></span>&le; %.1f mg"
      "<span style=\"background:#b58100\"></span>&le; %.1f mg"
      "<span style=\"background:#c62828\"></span>more</p>\n",
      0.5 * limit, limit);
  h += "</div>\n</section>\n";

  return h;
}

std::string posesHtml(const CalibrationFile& f) {
  const FitResult& fit = f.fit;
  std::string h;
  h += "<section id=\"poses\">\n<h2>Poses, by target</h2>\n<table>\n<tr><th>Target</th>"
       "<th class=\"num\">Mean reading v (g)</th><th class=\"num\">Samples</th>"
       "<th class=\"num\">Hold (s)</th><th class=\"num\">Temp. (&deg;C)</th>"
       "<th class=\"num\">Residual (mg)</th></tr>\n";
  for (const std::size_t i : report::byTarget(f)) {
    const Observation& o = f.observations[i];
    const double res = i < fit.residuals_g.size() ? 1000 * fit.residuals_g[i] : NAN;
    h += format(
        "<tr><td>%s</td><td class=\"num\">%+.4f, %+.4f, %+.4f</td>"
        "<td class=\"num\">%zu</td><td class=\"num\">%.1f</td><td class=\"num\">",
        targetLabel(o.target).c_str(), o.mean(0), o.mean(1), o.mean(2), o.samples,
        o.t_end - o.t_start);
    h += std::isnan(o.temperature) ? std::string("&ndash;") : format("%.1f", o.temperature);
    h += format("</td><td class=\"num\">%+.2f</td></tr>\n", res);
  }
  h += "</table>\n</section>\n";

  return h;
}

std::string recordHtml(const ReportRecord& r) {
  const auto field = [](const std::string& v) {
    return v.empty() ? std::string("<span class=\"blank\">&nbsp;</span>") : esc(v);
  };
  std::string h = "<section id=\"record\" class=\"record\">\n<h2>Record</h2>\n<table>\n";
  row(h, "Operator", field(r.operator_name));
  row(h, "Device asset number", field(r.asset));
  row(h, "Notes", field(r.notes));
  h += "</table>\n</section>\n";
  return h;
}

std::string signatureHtml() {
  return "<section id=\"signature\" class=\"signature\">\n<div>Signature of the operator</div>"
         "\n<div>Date</div>\n</section>\n";
}

std::string footerHtml(const std::string& source_name) {
  std::string h;
  h += "<footer>Generated by icocal " ICOCAL_VERSION " from a " +
       std::string(kCalibrationFileFormat) + format(" version %d file", kCalibrationFileVersion) +
       (source_name.empty() ? std::string() : " (" + esc(source_name) + ")") +
       "; check it with <code>icocal info</code>. Method: Ye &amp; Su (2015), icosahedron "
       "design of experiments.</footer>\n";
  // Marks the page as fully loaded for automated checks (headless browsers, --dump-dom).
  h += R"(<script>
window.addEventListener('error', function () {
  document.body.setAttribute('data-report-check', 'error');
});
(function () {
  var ok = document.getElementById('coverage') && document.getElementById('residuals') &&
           document.getElementById('verdict') && document.getElementById('parameters');
  if (document.body.getAttribute('data-report-check') === 'pending')
    document.body.setAttribute('data-report-check', ok ? 'ok' : 'incomplete');
})();
</script>
</body>
</html>
)";
  return h;
}

}  // namespace

std::string calibrationReportHtml(const CalibrationFile& f, const std::string& source_name,
                                  const VerdictThresholds& th, const ReportRecord& record) {
  // Two A4 pages (Chromium's print of tests/data/golden.icocal.json: 2): who, what, the
  // verdict and the numbers first; the figures, the poses and the signature after.
  std::string h = pageHead(f);
  h += headerHtml(f, source_name);
  h += verdictHtml(judgeCalibration(f, th));
  h += deviceHtml(f);
  h += recordHtml(record);
  h += parametersHtml(f);
  h += qualityHtml(f, th);
  h += figuresHtml(f, th);
  h += posesHtml(f);
  h += signatureHtml();
  h += footerHtml(source_name);
  return h;
}

}  // namespace icocal
