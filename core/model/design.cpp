#include "core/model/design.hpp"

#include <algorithm>
#include <cmath>
#include <locale>
#include <numbers>
#include <sstream>

#include <Eigen/Dense>

namespace icocal {
namespace {

// An eigenvalue of M below this fraction of the largest counts as zero. Not machine precision:
// poses within about a degree of the axes excite the cross-axis terms so weakly that noise
// swamps them (λ ≈ tilt²), so they are refused as not identifying those terms. The
// icosahedron's smallest/largest eigenvalue ratio is 0.2.
constexpr double kRankTolerance = 1e-5;

/// ∂f/∂x (9×3) of the regressor, for the gradient of d(x).
Eigen::Matrix<double, 9, 3> regressorJacobian(const Vec3& x) {
  Eigen::Matrix<double, 9, 3> J = Eigen::Matrix<double, 9, 3>::Zero();
  J(0, 0) = J(1, 1) = J(2, 2) = 1.0;
  J(3, 0) = 2 * x(0);
  J(4, 1) = 2 * x(1);
  J(5, 2) = 2 * x(2);
  J(6, 0) = x(1), J(6, 1) = x(0);
  J(7, 0) = x(2), J(7, 2) = x(0);
  J(8, 1) = x(2), J(8, 2) = x(1);
  return J;
}

/// Points spread evenly over the unit sphere (Fibonacci lattice).
std::vector<Vec3> sphereGrid(int n) {
  std::vector<Vec3> points;
  points.reserve(n);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(1.0 - z * z);
    points.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return points;
}

const std::vector<Vec3>& searchGrid() {
  static const std::vector<Vec3> grid = sphereGrid(1500);
  return grid;
}

/// Eigen-decomposition of M; eigenvalues ascending.
Eigen::SelfAdjointEigenSolver<Mat9> momentEigen(const Mat9& m) {
  return Eigen::SelfAdjointEigenSolver<Mat9>(m);
}

int rankOf(const Eigen::SelfAdjointEigenSolver<Mat9>& eig) {
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  if (!(largest > 0)) return 0;
  int rank = 0;
  for (int i = 0; i < 9; ++i) rank += eig.eigenvalues()(i) > kRankTolerance * largest;
  return rank;
}

std::vector<Vec3> normalised(std::span<const Vec3> directions) {
  std::vector<Vec3> unit;
  unit.reserve(directions.size());
  for (const Vec3& d : directions) {
    const double n = d.norm();
    if (n > 0 && std::isfinite(n)) unit.push_back(d / n);
  }
  return unit;
}

double angleBetween(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

Regressor regressor(const Vec3& v) {
  Regressor f;
  f << v(0), v(1), v(2), v(0) * v(0), v(1) * v(1), v(2) * v(2), v(0) * v(1), v(0) * v(2),
      v(1) * v(2);
  return f;
}

const std::array<Vec3, kTargetCount>& icosahedronTargets() {
  static const std::array<Vec3, kTargetCount> targets = [] {
    const double s5 = std::sqrt(5.0);
    const double a = std::sqrt(2.0 / (5.0 + s5));
    const double b = (1.0 + s5) / std::sqrt(10.0 + 2.0 * s5);
    // Table 2 of the paper, rows 1..12.
    return std::array<Vec3, kTargetCount>{
        Vec3(0, -a, -b), Vec3(0, a, -b), Vec3(0, -a, b), Vec3(0, a, b),
        Vec3(-a, -b, 0), Vec3(a, -b, 0), Vec3(-a, b, 0), Vec3(a, b, 0),
        Vec3(-b, 0, -a), Vec3(b, 0, -a), Vec3(-b, 0, a), Vec3(b, 0, a),
    };
  }();
  return targets;
}

Vec3 tiltAnglesDeg(const Vec3& x) {
  const Vec3 u = x.normalized();
  Vec3 deg;
  for (int i = 0; i < 3; ++i)
    deg(i) = std::acos(std::clamp(u(i), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  return deg;
}

double icosahedronDetMoment() {
  // Closed form, not computed from the targets (so a D-efficiency of 1 checks momentMatrix and
  // regressor): the 12 vertices are a spherical 5-design, so M has the moments of the uniform
  // distribution on the sphere: E[x²] = 1/3, E[x⁴] = 1/5, E[x²y²] = 1/15, odd moments 0. M is
  // block diagonal: (1/3) I for the linear terms, a = 1/5 on and b = 1/15 off the diagonal for
  // the squares (det (a − b)²(a + 2b) = 4/675), (1/15) I for the products:
  // det M = (1/27) (4/675) (1/3375) = 4/61509375 ≈ 6.50307e-8.
  return 4.0 / 61509375.0;
}

Mat9 momentMatrix(std::span<const Vec3> points) {
  Mat9 m = Mat9::Zero();
  if (points.empty()) return m;
  for (const Vec3& x : points) {
    const Regressor f = regressor(x);
    m.selfadjointView<Eigen::Lower>().rankUpdate(f);
  }
  m.triangularView<Eigen::StrictlyUpper>() = m.transpose();
  return m / static_cast<double>(points.size());
}

double predictionVariance(const Vec3& x, const Mat9& moment_inverse) {
  const Regressor f = regressor(x);
  return f.dot(moment_inverse * f);
}

PredictionVarianceMaximum maxPredictionVariance(const Mat9& moment_inverse) {
  // Coarse search over a dense grid, then projected gradient ascent from the best few cells:
  // d is a quartic on the sphere and may peak between grid points.
  const auto& grid = searchGrid();
  std::vector<std::pair<double, int>> scored;
  scored.reserve(grid.size());
  for (int i = 0; i < static_cast<int>(grid.size()); ++i)
    scored.emplace_back(predictionVariance(grid[i], moment_inverse), i);
  const int starts = std::min<int>(8, static_cast<int>(scored.size()));
  std::partial_sort(scored.begin(), scored.begin() + starts, scored.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });

  PredictionVarianceMaximum best{scored[0].first, grid[scored[0].second]};
  for (int s = 0; s < starts; ++s) {
    Vec3 x = grid[scored[s].second];
    double value = scored[s].first;
    double step = 0.05;
    for (int it = 0; it < 200 && step > 1e-12; ++it) {
      const Regressor f = regressor(x);
      const Vec3 grad = 2.0 * regressorJacobian(x).transpose() * (moment_inverse * f);
      const Vec3 tangent = grad - grad.dot(x) * x;
      const double tn = tangent.norm();
      if (tn < 1e-14) break;
      const Vec3 candidate = (x + step * tangent / tn).normalized();
      const double cv = predictionVariance(candidate, moment_inverse);
      if (cv > value) {
        x = candidate, value = cv;
        step *= 1.5;
      } else {
        step *= 0.3;
      }
    }
    if (value > best.value) best = {value, x};
  }
  return best;
}

int designRank(std::span<const Vec3> directions) {
  const std::vector<Vec3> unit = normalised(directions);
  if (unit.empty()) return 0;
  return rankOf(momentEigen(momentMatrix(unit)));
}

DesignMetrics evaluateDesign(std::span<const Vec3> directions) {
  DesignMetrics m;
  const std::vector<Vec3> unit = normalised(directions);
  m.points = unit.size();
  if (unit.empty()) return m;
  m.moment = momentMatrix(unit);
  const auto eig = momentEigen(m.moment);
  m.rank = rankOf(eig);
  m.det_moment = m.rank == 9 ? eig.eigenvalues().prod() : 0.0;
  if (m.rank < 9) return m;
  // (det M(ξ_N) / det M(ξ*))^(1/p): eq. 28, which the paper prints without det.
  m.d_efficiency = std::pow(m.det_moment / icosahedronDetMoment(), 1.0 / kParameterCount);
  m.moment_inverse = eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
                     eig.eigenvectors().transpose();
  const PredictionVarianceMaximum peak = maxPredictionVariance(m.moment_inverse);
  m.max_prediction_variance = peak.value;
  m.max_direction = peak.direction;
  m.g_efficiency = kParameterCount / peak.value;
  return m;
}

std::string describeRankDeficiency(std::span<const Vec3> directions) {
  const std::vector<Vec3> unit = normalised(directions);
  const std::size_t n = unit.size();
  std::ostringstream out;
  out.imbue(std::locale::classic());  // a '.' whatever std::locale::global says
  if (n < static_cast<std::size_t>(kParameterCount)) {
    out << n << (n == 1 ? " pose gives" : " poses give") << " at most " << n
        << " equations for the 9 parameters: capture at least " << kParameterCount - n
        << " more, spread over the 12 icosahedron targets.";
    return out.str();
  }
  const auto eig = momentEigen(momentMatrix(unit));
  const int rank = rankOf(eig);
  if (rank == kParameterCount) return {};

  out << "The " << n << " poses identify only " << rank << " of the 9 parameters";

  // All poses in nearly one direction: the device was hardly turned, or a wrong zero or
  // scale lets the offset swamp gravity so every reading points the same way.
  Vec3 mean_direction = Vec3::Zero();
  for (const Vec3& u : unit) mean_direction += u;
  if (mean_direction.norm() > 1e-9) {
    mean_direction.normalize();
    double spread = 0.0;
    for (const Vec3& u : unit) spread = std::max(spread, angleBetween(u, mean_direction));
    if (spread < std::numbers::pi / 6) {
      out << ": all of them point within "
          << static_cast<int>(std::ceil(spread * 180 / std::numbers::pi))
          << "° of one direction. Turn the device through the 12 targets; if it was turned, the "
             "input zero (--zero) or units per g (--scale) are wrong and the offset hides gravity.";
      return out.str();
    }
  }

  // Each null direction of M is a combination of regressor terms the poses never excite;
  // name the model parameters mostly inside that null space (linear → offset, square →
  // sensitivity, product → cross-axis).
  static const char* kTermParameter[9] = {"Ox",  "Oy",  "Oz",  "Sxx", "Syy",
                                          "Szz", "Sxy", "Sxz", "Syz"};
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  std::array<double, 9> weight{};
  for (int k = 0; k < 9; ++k) {
    if (eig.eigenvalues()(k) > kRankTolerance * largest) continue;
    for (int i = 0; i < 9; ++i) weight[i] += eig.eigenvectors()(i, k) * eig.eigenvectors()(i, k);
  }
  std::vector<std::string> names;
  bool cross = false;
  for (int i = 0; i < 9; ++i) {
    if (weight[i] > 0.5) {
      names.emplace_back(kTermParameter[i]);
      cross = cross || i >= 6;
    }
  }
  if (names.empty() || names.size() == 9) {
    out << ": the poses lie on a regular pattern (a plane or a cone) that leaves "
        << kParameterCount - rank << " combinations of the parameters undetermined";
  } else {
    out << ": ";
    for (std::size_t i = 0; i < names.size(); ++i)
      out << (i ? (i + 1 == names.size() ? " and " : ", ") : "") << names[i];
    out << (names.size() == 1 ? " is" : " are") << " not determined";
  }
  if (cross) {
    out << " (the cross-axis terms need poses that tilt two axes at once; axis-aligned poses, "
           "as in the classic 6-position calibration, never excite them)";
  }
  out << ". Add poses at the tilted icosahedron targets (each tilts two axes by 31.7° and 58.3° "
         "from gravity) until all 9 are identified.";
  return out.str();
}

NextPose nextPose(std::span<const Vec3> captured_directions,
                  const std::array<bool, kTargetCount>& target_captured) {
  const auto& targets = icosahedronTargets();
  const std::vector<Vec3> unit = normalised(captured_directions);
  NextPose next;
  const DesignMetrics metrics = unit.size() >= 9 ? evaluateDesign(unit) : DesignMetrics{};
  if (metrics.rank == kParameterCount) {
    // Wynn–Fedorov: the point of largest d(x, ξ) increases det M the most.
    double best = -1.0;
    for (int k = 0; k < kTargetCount; ++k) {
      if (target_captured[k]) continue;
      const double d = predictionVariance(targets[k], metrics.moment_inverse);
      if (d > best) best = d, next.target = k;
    }
    if (next.target) {
      next.direction = targets[*next.target];
      next.prediction_variance = best;
    } else {
      next.direction = metrics.max_direction;
      next.prediction_variance = metrics.max_prediction_variance;
    }
    return next;
  }
  // Before rank 9: the uncaptured target farthest from everything captured.
  double best = -1.0;
  for (int k = 0; k < kTargetCount; ++k) {
    if (target_captured[k]) continue;
    double nearest = std::numbers::pi;
    for (const Vec3& u : unit) nearest = std::min(nearest, angleBetween(u, targets[k]));
    if (nearest > best + 1e-12) best = nearest, next.target = k;
  }
  if (next.target) next.direction = targets[*next.target];
  return next;
}

}  // namespace icocal
