#include "core/files/fit_json.hpp"

#include <cmath>

namespace icocal {

nlohmann::json toJson(const Mat3& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2)});
  return rows;
}

nlohmann::json toJson(const Vec3& v) {
  return {v(0), v(1), v(2)};
}

nlohmann::json fitResultToJson(const FitResult& fit) {
  nlohmann::json j;
  j["S"] = toJson(fit.calibration.S);
  j["O"] = toJson(fit.calibration.O);
  j["stderr"] = std::vector<double>(fit.standard_errors.begin(), fit.standard_errors.end());
  j["d_efficiency"] = fit.design.d_efficiency;
  j["g_efficiency"] = fit.design.g_efficiency;
  j["max_prediction_variance"] = fit.design.max_prediction_variance;
  j["mse_before_g2"] = fit.mse_before_g2;
  j["mse_after_g2"] = fit.mse_after_g2;
  j["error_before_mg"] = fit.error_before_mg;
  j["error_after_mg"] = fit.error_after_mg;
  j["method"] = std::string(toString(fit.method));
  j["model"] = fit.model;
  j["held"] = heldNames(fit.held);
  j["iterations"] = fit.iterations;
  j["observations"] = fit.observations;
  j["rejected"] = fit.rejected;
  std::vector<double> residuals_mg;
  for (double r : fit.residuals_g) residuals_mg.push_back(r * 1000.0);
  j["residuals_mg"] = residuals_mg;
  j["chi2"] = fit.chi2;
  j["dof"] = fit.dof;
  j["covariance_scale"] = fit.covariance_scale;
  j["noise_from_residuals"] = fit.noise_from_residuals;
  j["warnings"] = fit.warnings;
  return j;
}

void addVerdictJson(nlohmann::json& j, const PosesVerdict& v, const GravitySetting& gravity) {
  std::vector<std::size_t> outliers, undecided;
  for (std::size_t i : v.verdict.outliers) outliers.push_back(i + 1);
  for (std::size_t i : v.verdict.undecided) undecided.push_back(i + 1);
  j["verdict"] = {{"good_enough", v.verdict.good_enough},
                  {"reasons", v.verdict.reasons},
                  {"outliers", outliers},
                  {"undecided_outliers", undecided}};
  j["gravity_m_s2"] = gravity.g_m_s2;
  j["gravity_source"] = gravity.source;
  j["temperature_span_c"] = std::isfinite(v.temperature_span_c)
                                ? nlohmann::json(v.temperature_span_c)
                                : nlohmann::json(nullptr);
}

}  // namespace icocal
