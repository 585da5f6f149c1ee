// What the sphere's heat map shows for a set of captured directions: the scaled prediction
// variance d(x, ξ) once nine independent poses are in, angular coverage before that.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "core/model/design.hpp"

namespace icocal::ui {

/// Heat-map settings the sphere shader and the legend share.
struct HeatMap {
  enum class Mode { kNone, kCoverage, kPredictionVariance };
  static constexpr int kMaxPoses = 64;          ///< poses the coverage shader takes
  static constexpr double kVarianceMin = 9.0;   ///< d = p = 9: G-optimal everywhere
  static constexpr double kVarianceMax = 90.0;  ///< top of the log scale
  static constexpr double kCoverageMaxDeg = 90.0;

  Mode mode = Mode::kNone;
  Mat9 moment_inverse = Mat9::Zero();  ///< M⁻¹ of the captured design (kPredictionVariance)
  std::vector<Vec3> poses;             ///< captured unit directions (kCoverage; ≤ kMaxPoses)
  double scale_min = 0.0;              ///< value at the bottom of the scale
  double scale_max = 1.0;              ///< value at the top of the scale
  bool log_scale = false;

  /// Legend title with units.
  std::string title() const;
  /// The value the map shows at direction x (d, or degrees to the nearest pose).
  double valueAt(const Vec3& x) const;
  /// Position 0…1 of a value on the colour scale (same formula as sphere.frag).
  float normalised(double value) const;
};

/// Heat map of the captured directions (normalised here; posterior: pass calibrated A_i).
HeatMap heatMapFor(std::span<const Vec3> directions);

}  // namespace icocal::ui
