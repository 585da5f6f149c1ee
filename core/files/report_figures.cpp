#include "core/files/report_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include <locale.h>  // newlocale, uselocale (POSIX)

#include "core/model/design.hpp"

namespace icocal::report {

std::string format(const char* fmt, ...) {
  // In the C locale whatever setlocale() the program made: the SVG's coordinates must be
  // written with '.', and the page reads the same everywhere. uselocale() changes this
  // thread's locale only, for this call.
  static const locale_t c_locale = ::newlocale(LC_ALL_MASK, "C", locale_t(0));
  const locale_t previous = ::uselocale(c_locale);
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  ::uselocale(previous);
  return buf;
}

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

const char* residualColour(double residual_mg, double limit_mg) {
  const double a = std::abs(residual_mg);
  if (a <= 0.5 * limit_mg) return "#1a7f37";
  if (a <= limit_mg) return "#b58100";
  return "#c62828";
}

// Pose coverage: both hemispheres in orthographic view from +z, targets as rings, captured
// calibrated directions as dots coloured by residual.
std::vector<std::size_t> byTarget(const CalibrationFile& f) {
  std::vector<std::size_t> order(f.observations.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const int ta = f.observations[a].target, tb = f.observations[b].target;
    const int ka = ta == kFreePose ? 1000 : ta, kb = tb == kFreePose ? 1000 : tb;
    return ka < kb;
  });
  return order;
}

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
    svg += format("<text x=\"%.0f\" y=\"%.0f\" font-size=\"14\" fill=\"#555\">+x</text>\n",
                  cx[h] + r + 3, cy + 4);
    svg += format(
        "<text x=\"%.0f\" y=\"%.0f\" font-size=\"14\" fill=\"#555\" "
        "text-anchor=\"middle\">+y</text>\n",
        cx[h], cy - r - 4);
    svg += format("<text x=\"%.0f\" y=\"%.0f\" font-size=\"15\" text-anchor=\"middle\">%s</text>\n",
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
      svg += format(
          "<text x=\"%.1f\" y=\"%.1f\" font-size=\"14\" font-weight=\"bold\" "
          "fill=\"#1f4e79\">T%d</text>\n",
          x + 10, y - 8, k + 1);
    }
  }
  for (std::size_t i = 0; i < f.observations.size(); ++i) {
    const Observation& o = f.observations[i];
    const Vec3 a = f.calibratedFromG(o.mean, o.temperature);
    if (!(a.norm() > 0)) continue;
    const Vec3 u = a.normalized();
    const double res_mg = i < f.fit.residuals_g.size() ? 1000 * f.fit.residuals_g[i] : NAN;
    for (int h = 0; h < 2; ++h) {
      if (!inHalf(u, h)) continue;
      svg += format(
          "<circle class=\"pose\" cx=\"%.1f\" cy=\"%.1f\" r=\"5\" fill=\"%s\" "
          "stroke=\"#000\" stroke-width=\"0.5\"><title>%s: residual %.2f mg</title></circle>\n",
          cx[h] + r * u(0), cy - r * u(1), residualColour(res_mg, limit_mg),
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
    svg += format("<text x=\"%.0f\" y=\"%.1f\" font-size=\"14\" text-anchor=\"end\">%g</text>\n",
                  left - 5, y + 3, v);
  }
  svg += format(
      "<text x=\"14\" y=\"%.0f\" font-size=\"14\" transform=\"rotate(-90 14 %.0f)\" "
      "text-anchor=\"middle\">|A| &#8722; 1 g (mg)</text>\n",
      y0, y0);
  if (limit_mg < axis)
    for (int sign : {-1, 1})
      svg += format(
          "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"#c62828\" "
          "stroke-dasharray=\"5 3\"/>\n",
          left, y0 - sign * half * limit_mg / axis, right, y0 - sign * half * limit_mg / axis);
  const double slot = n ? width / double(n) : width;
  // Bars in target order (T1, T2, …), as the pose table lists them.
  std::vector<std::size_t> order = byTarget(f);
  if (order.size() != n) {
    order.resize(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
  }
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = order[j];
    const double mg = 1000 * f.fit.residuals_g[i];
    const double h = half * mg / axis;
    const double x = left + slot * double(j) + slot * 0.15;
    const int target = i < f.observations.size() ? f.observations[i].target : kFreePose;
    svg += format(
        "<rect class=\"bar\" x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
        "fill=\"%s\"><title>%s: %.3f mg</title></rect>\n",
        x, h >= 0 ? y0 - h : y0, slot * 0.7, std::max(std::abs(h), 0.5),
        residualColour(mg, limit_mg), targetLabel(target).c_str(), mg);
    svg += format("<text x=\"%.1f\" y=\"%.0f\" font-size=\"13\" text-anchor=\"middle\">%s</text>\n",
                  x + slot * 0.35, y0 + half + 18, targetLabel(target).c_str());
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace icocal::report
