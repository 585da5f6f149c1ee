#include "ui/scene/heat_map.hpp"

#include <algorithm>
#include <cmath>

#include "ui/scene/geometry.hpp"

namespace icocal::ui {

std::string HeatMap::title() const {
  switch (mode) {
    case Mode::kPredictionVariance:
      return "Prediction variance d(x, \xce\xbe) (9 = optimal)";
    case Mode::kCoverage:
      return "Angle to nearest pose (\xc2\xb0)";
    case Mode::kNone:
      return "No poses yet";
  }
  return {};
}

double HeatMap::valueAt(const Vec3& x) const {
  const Vec3 u = x.normalized();
  if (mode == Mode::kPredictionVariance) return predictionVariance(u, moment_inverse);
  if (mode == Mode::kCoverage) {
    double nearest = 180.0;
    for (const Vec3& p : poses) nearest = std::min(nearest, angleBetweenDeg(u, p));
    return nearest;
  }
  return NAN;
}

float HeatMap::normalised(double value) const {
  double t = 0.0;
  if (log_scale)
    t = std::log(std::max(value, scale_min) / scale_min) / std::log(scale_max / scale_min);
  else
    t = (value - scale_min) / (scale_max - scale_min);
  return static_cast<float>(std::clamp(t, 0.0, 1.0));
}

HeatMap heatMapFor(std::span<const Vec3> directions) {
  HeatMap h;
  std::vector<Vec3> unit;
  for (const Vec3& d : directions)
    if (d.allFinite() && d.norm() > 0.0) unit.push_back(d.normalized());
  if (unit.empty()) return h;
  const DesignMetrics metrics = evaluateDesign(unit);
  if (metrics.rank == kParameterCount) {
    h.mode = HeatMap::Mode::kPredictionVariance;
    h.moment_inverse = metrics.moment_inverse;
    h.scale_min = HeatMap::kVarianceMin;
    h.scale_max = HeatMap::kVarianceMax;
    h.log_scale = true;
  } else {
    h.mode = HeatMap::Mode::kCoverage;
    if (unit.size() > HeatMap::kMaxPoses) unit.resize(HeatMap::kMaxPoses);
    h.poses = std::move(unit);
    h.scale_min = 0.0;
    h.scale_max = HeatMap::kCoverageMaxDeg;
  }
  return h;
}

}  // namespace icocal::ui
