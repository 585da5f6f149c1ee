#include "core/files/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "core/model/design.hpp"

namespace icocal {
namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

// Text for HTML content and attribute values.
std::string esc(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += (static_cast<unsigned char>(c) < 0x20 && c != '\t') ? ' ' : c;
    }
  }
  return out;
}

std::string targetLabel(int target) {
  if (target == kFreePose) return "free";
  std::string label = "T";  // (not "T" + …: GCC 12 warns falsely about that, -Wrestrict)
  label += std::to_string(target + 1);
  return label;
}

double residualRmsMg(const FitResult& fit) {
  if (fit.residuals_g.empty()) return NAN;
  double sum = 0;
  for (double r : fit.residuals_g) sum += r * r;
  return 1000.0 * std::sqrt(sum / double(fit.residuals_g.size()));
}

// Colour of a pose by its residual against the RMS limit.
const char* residualColour(double residual_mg, double limit_mg) {
  const double a = std::abs(residual_mg);
  if (a <= 0.5 * limit_mg) return "#1a7f37";
  if (a <= limit_mg) return "#b58100";
  return "#c62828";
}

// Pose coverage: both hemispheres in orthographic view from +z, targets as rings, captured
// calibrated directions as dots coloured by residual.
std::string coverageSvg(const CalibrationFile& f, double limit_mg) {
  const double r = 100, cy = 125, cx[2] = {125, 375};
  std::string svg = format(
      "<svg id=\"coverage\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 500 270\" "
      "width=\"500\" height=\"270\" role=\"img\" aria-label=\"Pose coverage on the sphere\">\n");
  const char* titles[2] = {"upper half (z &#8805; 0)", "lower half (z &#8804; 0)"};
  for (int h = 0; h < 2; ++h) {
    svg += format(
        "<circle cx=\"%.0f\" cy=\"%.0f\" r=\"%.0f\" fill=\"#f4f6f8\" "
        "stroke=\"#555\" stroke-width=\"1\"/>\n",
        cx[h], cy, r);
    for (double ring : {30.0, 60.0})  // elevation circles
      svg += format(
          "<circle cx=\"%.0f\" cy=\"%.0f\" r=\"%.1f\" fill=\"none\" stroke=\"#ccc\" "
          "stroke-dasharray=\"3 3\"/>\n",
          cx[h], cy, r * std::cos(ring * M_PI / 180.0));
    svg += format("<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"#ccc\"/>\n",
                  cx[h] - r, cy, cx[h] + r, cy);
    svg += format("<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"#ccc\"/>\n",
                  cx[h], cy - r, cx[h], cy + r);
    svg += format("<text x=\"%.0f\" y=\"%.0f\" font-size=\"10\" fill=\"#555\">+x</text>\n",
                  cx[h] + r + 3, cy + 4);
    svg += format(
        "<text x=\"%.0f\" y=\"%.0f\" font-size=\"10\" fill=\"#555\" "
        "text-anchor=\"middle\">+y</text>\n",
        cx[h], cy - r - 4);
    svg += format("<text x=\"%.0f\" y=\"%.0f\" font-size=\"12\" text-anchor=\"middle\">%s</text>\n",
                  cx[h], cy + r + 22, titles[h]);
  }
  // The equator is the rim of both discs: what lies near it is drawn in both.
  const auto inHalf = [](const Vec3& u, int half) {
    return half == 0 ? u(2) >= -0.05 : u(2) <= 0.05;
  };
  const auto& targets = icosahedronTargets();
  for (int k = 0; k < kTargetCount; ++k) {
    const Vec3& u = targets[std::size_t(k)];
    for (int h = 0; h < 2; ++h) {
      if (!inHalf(u, h)) continue;
      const double x = cx[h] + r * u(0), y = cy - r * u(1);
      svg += format(
          "<circle class=\"target\" cx=\"%.1f\" cy=\"%.1f\" r=\"9\" fill=\"none\" "
          "stroke=\"#1f4e79\" stroke-width=\"1.5\"><title>target T%d</title></circle>\n",
          x, y, k + 1);
      svg += format("<text x=\"%.1f\" y=\"%.1f\" font-size=\"9\" fill=\"#1f4e79\">T%d</text>\n",
                    x + 10, y - 8, k + 1);
    }
  }
  for (std::size_t i = 0; i < f.observations.size(); ++i) {
    const Observation& o = f.observations[i];
    const Vec3 a = f.fit.calibration.apply(o.mean);
    if (!(a.norm() > 0)) continue;
    const Vec3 u = a.normalized();
    const double res_mg = i < f.fit.residuals_g.size() ? 1000 * f.fit.residuals_g[i] : NAN;
    for (int h = 0; h < 2; ++h) {
      if (!inHalf(u, h)) continue;
      svg += format(
          "<circle class=\"pose\" cx=\"%.1f\" cy=\"%.1f\" r=\"5\" fill=\"%s\" "
          "stroke=\"#000\" stroke-width=\"0.5\"><title>pose %zu (%s): residual %.2f "
          "mg</title></circle>\n",
          cx[h] + r * u(0), cy - r * u(1), residualColour(res_mg, limit_mg), i + 1,
          targetLabel(o.target).c_str(), res_mg);
    }
  }
  svg += "</svg>\n";
  return svg;
}

// Residual |A| − 1 g per pose as bars, with the RMS limit as dashed lines when in view.
std::string residualSvg(const CalibrationFile& f, double limit_mg) {
  const std::size_t n = f.fit.residuals_g.size();
  double top = 1.0;
  for (double r : f.fit.residuals_g) top = std::max(top, 1000 * std::abs(r) * 1.15);
  // A round axis limit: 1, 2, 5 × 10^k mg.
  const double step = std::pow(10.0, std::floor(std::log10(top)));
  double axis = step;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * step >= top) {
      axis = m * step;
      break;
    }
  const double left = 60, right = 480, y0 = 120, half = 95;
  const double width = right - left;
  std::string svg = format(
      "<svg id=\"residuals\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 500 250\" "
      "width=\"500\" height=\"250\" role=\"img\" aria-label=\"Residual per pose\">\n");
  for (int t = -2; t <= 2; ++t) {
    const double v = axis * t / 2.0, y = y0 - half * t / 2.0;
    svg += format("<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"%s\"/>\n", left,
                  y, right, y, t == 0 ? "#333" : "#ddd");
    svg += format("<text x=\"%.0f\" y=\"%.1f\" font-size=\"10\" text-anchor=\"end\">%g</text>\n",
                  left - 5, y + 3, v);
  }
  svg += format(
      "<text x=\"14\" y=\"%.0f\" font-size=\"11\" transform=\"rotate(-90 14 %.0f)\" "
      "text-anchor=\"middle\">|A| &#8722; 1 g (mg)</text>\n",
      y0, y0);
  if (limit_mg < axis)
    for (int sign : {-1, 1})
      svg += format(
          "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"#c62828\" "
          "stroke-dasharray=\"5 3\"/>\n",
          left, y0 - sign * half * limit_mg / axis, right, y0 - sign * half * limit_mg / axis);
  const double slot = n ? width / double(n) : width;
  for (std::size_t i = 0; i < n; ++i) {
    const double mg = 1000 * f.fit.residuals_g[i];
    const double h = half * mg / axis;
    const double x = left + slot * double(i) + slot * 0.15;
    svg += format(
        "<rect class=\"bar\" x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
        "fill=\"%s\"><title>pose %zu: %.3f mg</title></rect>\n",
        x, h >= 0 ? y0 - h : y0, slot * 0.7, std::max(std::abs(h), 0.5),
        residualColour(mg, limit_mg), i + 1, mg);
    const int target = i < f.observations.size() ? f.observations[i].target : kFreePose;
    svg += format("<text x=\"%.1f\" y=\"%.0f\" font-size=\"9\" text-anchor=\"middle\">%s</text>\n",
                  x + slot * 0.35, y0 + half + 18, targetLabel(target).c_str());
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace

Verdict judgeCalibration(const CalibrationFile& file, const VerdictThresholds& th) {
  const FitJudgement j = judgeFit(file.fit, residualRmsMg(file.fit), th);
  Verdict v;
  v.good_enough = j.fails.empty();
  v.reasons = v.good_enough ? j.passes : j.fails;
  for (const std::string& w : file.fit.warnings) v.reasons.push_back("Note: " + w);
  return v;
}

std::string calibrationReportHtml(const CalibrationFile& f, const std::string& source_name,
                                  const VerdictThresholds& th) {
  const FitResult& fit = f.fit;
  const SensorIdentity& id = f.sensor;
  const Verdict verdict = judgeCalibration(f, th);
  const Params p = fit.calibration.toParams();
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<title>Accelerometer calibration: " + esc(id.name) + ", " + esc(f.created) + "</title>\n";
  h += R"(<style>
@page { size: A4; margin: 14mm; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Arial, Helvetica, sans-serif; font-size: 10.5pt; color: #111;
       max-width: 190mm; margin: 0 auto; padding: 8px; -webkit-print-color-adjust: exact;
       print-color-adjust: exact; }
h1 { font-size: 17pt; margin: 0 0 2px 0; }
h2 { font-size: 12.5pt; margin: 14px 0 6px 0; border-bottom: 1px solid #999; }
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
.figure svg { width: 100%; height: auto; }
.legend span { display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 10px; }
.small { font-size: 9pt; color: #444; }
section { page-break-inside: avoid; break-inside: avoid; }
footer { margin-top: 14px; font-size: 8.5pt; color: #555; }
</style>
</head>
)";
  h += "<body data-report-check=\"pending\">\n";
  h += "<header>\n<h1>Accelerometer calibration report</h1>\n";
  h += "<p class=\"sub\">" + esc(id.name) + " &middot; calibrated " + esc(f.created) +
       " (UTC) &middot; icocal " + esc(f.software_version);
  if (!source_name.empty()) h += " &middot; file " + esc(source_name);
  h += "</p>\n</header>\n";

  h += std::string("<section id=\"verdict\" class=\"verdict ") +
       (verdict.good_enough ? "good" : "bad") + "\">\n<h2>Verdict: " +
       (verdict.good_enough ? "good enough to use"
                            : "not good enough &mdash; repeat the calibration") +
       "</h2>\n<ul>\n";
  for (const std::string& reason : verdict.reasons) h += "<li>" + esc(reason) + "</li>\n";
  h += "</ul>\n</section>\n";

  h += "<section id=\"device\">\n<h2>Device</h2>\n<table>\n";
  const auto row = [&h](const std::string& k, const std::string& v) {
    h += "<tr><th>" + k + "</th><td>" + v + "</td></tr>\n";
  };
  row("Name", esc(id.name));
  row("Connection",
      esc(id.transport) + format(", VID:PID %04x:%04x", unsigned(id.vid), unsigned(id.pid)));
  row("Serial number", id.serial.empty() ? "(none reported)" : esc(id.serial));
  row("Profile", id.profile.empty() ? "(none)" : esc(id.profile));
  row("Raw units",
      esc(id.units) +
          format(", nominal %g per g, zero (%g, %g, %g)", id.input.sensitivity, id.input.zero(0),
                 id.input.zero(1), id.input.zero(2)) +
          (std::isfinite(id.input.range_g) ? format(", range &plusmn;%g g", id.input.range_g)
                                           : std::string()) +
          format(", %g Hz", id.rate_hz));
  row("Calibrated", esc(f.created) + " (UTC)");
  h += "</table>\n</section>\n";

  h += "<section id=\"parameters\">\n<h2>Calibration parameters</h2>\n";
  h += "<p class=\"small\">Model (Ye &amp; Su 2015, eq. 8): <b>a = S (v + O)</b>, v the reading "
       "in g from the nominal sensitivity and zero, S symmetric. Uncertainty: &plusmn; one "
       "standard error (" +
       esc(std::string(toString(fit.method))) + format(" fit of %zu poses", fit.observations) +
       (fit.covariance_scale > 1
            ? format(", scaled by the scatter, &times;%.2f", std::sqrt(fit.covariance_scale))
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
    h += std::string("<tr><td>") + kParameterNames[k] + "</td><td class=\"num\">" +
         (offset ? format("%.3f", 1000 * p(k)) : format("%.6f", p(k))) +
         "</td><td class=\"num\">&plusmn; " +
         (offset ? format("%.3f", 1000 * fit.standard_errors(k))
                 : format("%.6f", fit.standard_errors(k))) +
         "</td><td>" + (offset ? "mg" : "1 (dimensionless)") + "</td><td>" + meaning[k] +
         "</td></tr>\n";
  }
  h += "</table>\n</section>\n";

  h += "<section id=\"quality\">\n<h2>Quality</h2>\n<table>\n";
  row("Calibration error (mean |&nbsp;|a| &minus; 1 g&nbsp;|)",
      format("%.2f mg before &rarr; <b>%.2f mg</b> after", fit.error_before_mg,
             fit.error_after_mg));
  row("Mean squared error of |a| &minus; 1 g",
      format("%.3g g&sup2; before &rarr; %.3g g&sup2; after", fit.mse_before_g2, fit.mse_after_g2));
  row("Residual RMS over the poses",
      format("%.2f mg (limit %.1f mg)", residualRmsMg(fit), th.max_residual_rms_mg));
  row("D-efficiency / G-efficiency (posterior)",
      format("%.1f %% / %.1f %% (of the 12-pose icosahedron design)", 100 * fit.design.d_efficiency,
             100 * fit.design.g_efficiency));
  std::size_t covered = 0;
  bool seen[kTargetCount] = {};
  double t_min = INFINITY, t_max = -INFINITY, hold = 0;
  for (const Observation& o : f.observations) {
    if (o.target != kFreePose && !seen[o.target]) seen[o.target] = true, ++covered;
    if (!std::isnan(o.temperature))
      t_min = std::min(t_min, o.temperature), t_max = std::max(t_max, o.temperature);
    hold += o.t_end - o.t_start;
  }
  row("Poses",
      format("%zu (%zu of %d targets)", f.observations.size(), covered, kTargetCount) +
          (fit.rejected ? format(", %zu rejected as invalid", fit.rejected) : std::string()) +
          (f.observations.empty()
               ? std::string()
               : format(", mean hold %.1f s", hold / double(f.observations.size()))));
  if (fit.dof > 0) row("&chi;&sup2; / degrees of freedom", format("%.2f / %d", fit.chi2, fit.dof));
  if (std::isfinite(t_min)) row("Temperature", format("%.1f to %.1f &deg;C", t_min, t_max));
  h += "</table>\n</section>\n";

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

  h += "<section id=\"poses\">\n<h2>Poses</h2>\n<table>\n<tr><th>#</th><th>Target</th>"
       "<th class=\"num\">Mean reading v (g)</th><th class=\"num\">Samples</th>"
       "<th class=\"num\">Hold (s)</th><th class=\"num\">Temp. (&deg;C)</th>"
       "<th class=\"num\">Residual (mg)</th></tr>\n";
  for (std::size_t i = 0; i < f.observations.size(); ++i) {
    const Observation& o = f.observations[i];
    const double res = i < fit.residuals_g.size() ? 1000 * fit.residuals_g[i] : NAN;
    h += format(
        "<tr><td>%zu</td><td>%s</td><td class=\"num\">%+.4f, %+.4f, %+.4f</td>"
        "<td class=\"num\">%zu</td><td class=\"num\">%.1f</td><td class=\"num\">",
        i + 1, targetLabel(o.target).c_str(), o.mean(0), o.mean(1), o.mean(2), o.samples,
        o.t_end - o.t_start);
    h += std::isnan(o.temperature) ? std::string("&ndash;") : format("%.1f", o.temperature);
    h += format("</td><td class=\"num\">%+.2f</td></tr>\n", res);
  }
  h += "</table>\n</section>\n";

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

}  // namespace icocal
