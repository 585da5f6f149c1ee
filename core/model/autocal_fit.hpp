// Free-living autocalibration (docs/autocal.md): the symmetric-9 model with per-axis
// temperature coefficients, A = S (V + O + K (T − T0)), fitted to the means of still epochs by
// robust, weighted geometric maximum likelihood, with cluster-robust standard errors, the
// posterior D- and G-efficiency of the epochs, and the desk poses that would improve them most.
// Pure Eigen; callable from a worker thread (a progress callback may cancel the fit).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/design.hpp"
#include "core/model/fit.hpp"
#include "core/model/model.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// Parameters of the temperature model, in this order: the nine of Params, then Kx Ky Kz.
inline constexpr int kTemperatureParameterCount = 12;
inline constexpr const char* kTemperatureParameterNames[kTemperatureParameterCount] = {
    "Sxx", "Sxy", "Sxz", "Syy", "Syz", "Szz", "Ox", "Oy", "Oz", "Kx", "Ky", "Kz"};
using Params12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

/// A = S (V + O + K ∘ (T − T0)): a calibration with per-axis temperature slopes K (g/°C).
struct TemperatureCalibration {
  Calibration base;          ///< S and O
  Vec3 K = Vec3::Zero();     ///< g/°C; zero when the model has no temperature term
  double reference_c = 0.0;  ///< T0 (°C), the mean temperature of the epochs used
  bool uses_temperature = false;

  /// Calibrated acceleration of a reading v (g) at temperature t (°C; ignored without a term).
  Vec3 apply(const Vec3& v, double t) const;
  Params12 toParams() const;
  static TemperatureCalibration fromParams(const Params12& p, double reference_c, bool uses_t);
};

/// One still epoch of a free-living recording.
struct StillEpoch {
  Vec3 mean = Vec3::Zero();   ///< mean reading (g, uncalibrated)
  Vec3 sd = Vec3::Zero();     ///< per-axis sample SD within the epoch (g)
  std::uint32_t samples = 0;  ///< samples averaged (0: unknown)
  double temperature = NAN;   ///< mean temperature (°C), NaN when unknown
  double t_start = NAN;       ///< s (file clock), NaN when unknown
  /// Epochs with the same run id are consecutive still epochs of one bout: their errors are
  /// correlated (same posture, same strap), so the standard errors treat a run as one cluster.
  std::uint32_t run = 0;
};

enum class TemperatureMode { kAuto, kOn, kOff };
std::optional<TemperatureMode> parseTemperatureMode(std::string_view name);

struct AutocalOptions {
  /// Parameters of S and O held at 0 instead of fitted: the sub-models of a desk fit
  /// (HeldParameters, core/model/fit.hpp; kHoldCrossAxis is offset-scale-6). nullopt: chosen
  /// from the epochs' directions by identifiableSubModel, the rule fitCalibration uses (the
  /// cross-axis terms the epochs do not determine are held).
  std::optional<HeldParameters> held;
  TemperatureMode temperature = TemperatureMode::kAuto;
  /// kAuto uses the temperature term only when every epoch has a temperature and their SD
  /// across epochs is at least this (°C); below it K cannot be told from O.
  double min_temperature_sd_c = 1.0;
  /// |A| of a still device (in the output unit): 1 for output in units of local g.
  double gravity_norm = 1.0;
  /// Huber's tuning constant on the standardised residual z = r / σ_i: weight 1 for |z| ≤ c,
  /// c/|z| beyond.
  double huber_c = 2.0;
  /// Epochs with |z| above this get weight 0 (slow motion hidden in a still epoch): the loss
  /// is Huber's, redescending to 0 here.
  double reject_z = 6.0;
  int max_iterations = 100;
  double tolerance = 1e-10;  ///< relative parameter change that ends the iterations
  /// Called with the fraction done (0..1); returning false cancels the fit.
  std::function<bool(double)> progress;
};

/// The result of a free-living fit.
struct AutocalFit {
  TemperatureCalibration calibration;
  HeldParameters held{};              ///< S and O parameters held at 0 (core/model/fit.hpp)
  std::string model = "symmetric-9";  ///< modelName(held): symmetric-9, offset-scale-6, ...
  std::string temperature_reason;     ///< why the temperature term is in or out, in words
  Mat12 covariance = Mat12::Zero();   ///< cluster-robust; zero rows/columns for held ones
  Params12 standard_errors = Params12::Zero();
  std::size_t epochs = 0;        ///< finite epochs given
  std::size_t downweighted = 0;  ///< Huber weight < 1
  std::size_t rejected = 0;      ///< weight 0 (|z| > reject_z)
  std::size_t clusters = 0;      ///< runs the standard errors treat as independent
  double residual_sd_mg = 0.0;   ///< robust (MAD) SD of |A| − g over the epochs
  double excess_sd_mg = 0.0;     ///< model error per epoch beyond the sample noise
  double error_before_mg = 0.0;  ///< mean |(|V| − g)| · 1000 (GGIR's cal.error.start)
  double error_after_mg = 0.0;   ///< mean |(|A| − g)| · 1000 (cal.error.end)
  int iterations = 0;
  DesignMetrics design;  ///< posterior design metrics of the calibrated epochs

  /// Every parameter not fitted, by name: those of `held`, then Kx Ky Kz without a
  /// temperature term.
  std::vector<std::string> heldParameterNames() const;
  /// Whether parameter k (Params12 order) was held.
  bool isHeld(int k) const;
};

/// Fits the model to still epochs. Refuses fewer epochs than parameters, epochs that do not
/// determine an offset or a scale (with the reason), or a diverging refinement; returns
/// Error{"cancelled"} when the progress callback says so.
Result<AutocalFit> fitAutocalibration(std::span<const StillEpoch> epochs,
                                      const AutocalOptions& options = {});

/// Geometric residual |S(v + O + K(T − T0))| − g and, when asked, its gradient (Params12).
double temperatureResidual(const TemperatureCalibration& c, const Vec3& v, double t, double g,
                           Params12* jacobian = nullptr);

/// The sphere criterion of GGIR: every axis has a still mean below −crit and one above +crit.
struct SphereCoverage {
  Vec3 min = Vec3::Constant(INFINITY);
  Vec3 max = Vec3::Constant(-INFINITY);
  bool covered(double crit = 0.3) const {
    return (min.array() < -crit).all() && (max.array() > crit).all();
  }
  void add(const Vec3& v) {
    min = min.cwiseMin(v);
    max = max.cwiseMax(v);
  }
};

/// Desk poses that would complete a free-living design. The free-living epochs are taken as a
/// design measure with the weight of `free_living_weight` desk poses (12: one desk session);
/// each suggested icosahedron target adds one pose (a target may recur). Greedy: each step adds
/// the target that raises det M most, until the goal or `max_poses` (three desk tours).
struct DeskTopUp {
  std::vector<int> targets;     ///< 1-based target numbers, in the order to take them
  std::vector<double> d_after;  ///< D-efficiency after each of them
  std::optional<int> to_reach;  ///< how many of them reach `goal`; nullopt if max_poses do not
  double d_free_living = 0.0;   ///< D-efficiency of the epochs alone
};
DeskTopUp suggestDeskTopUp(std::span<const Vec3> directions, double goal = 0.9,
                           double free_living_weight = 12.0, int max_poses = 36);

}  // namespace icocal
