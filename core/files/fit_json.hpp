// The JSON form of a fit, whose keys are a contract other tools read (`icocal fit --json`).
#pragma once

#include <nlohmann/json.hpp>

#include "core/model/fit.hpp"

namespace icocal {

/// `S` (3×3), `O` (3), `stderr` (9, Params order), `d_efficiency`, `g_efficiency`,
/// `mse_before_g2`, `mse_after_g2`, `error_before_mg`, `error_after_mg`, `method`,
/// `iterations`, `observations`; also `rejected`, `residuals_mg`, `chi2`, `dof`,
/// `covariance_scale`, `max_prediction_variance` and `warnings`.
nlohmann::json fitResultToJson(const FitResult& fit);

/// A 3×3 matrix as rows, and a vector as an array.
nlohmann::json toJson(const Mat3& m);
nlohmann::json toJson(const Vec3& v);

}  // namespace icocal
