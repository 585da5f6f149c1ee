// The JSON form of a fit, whose keys are a contract other tools read (`icocal fit --json`).
#pragma once

#include <nlohmann/json.hpp>

#include "core/capture/session.hpp"
#include "core/model/fit.hpp"
#include "core/model/gravity.hpp"

namespace icocal {

/// `S` (3×3), `O` (3), `stderr` (9, Params order), `d_efficiency`, `g_efficiency`,
/// `mse_before_g2`, `mse_after_g2`, `error_before_mg`, `error_after_mg`, `method`,
/// `iterations`, `observations`; also `rejected`, `residuals_mg`, `chi2`, `dof`,
/// `covariance_scale`, `max_prediction_variance` and `warnings`; `model` ("symmetric-9",
/// "offset-scale-6", …) and `held` (names of the parameters held at their prior).
nlohmann::json fitResultToJson(const FitResult& fit);

/// Adds the verdict keys of `icocal calibrate --json` and `icocal fit --json`: `verdict`
/// {`good_enough`, `reasons`, `outliers` (1-based pose numbers in the order of the poses)},
/// `gravity_m_s2`, `gravity_source` and `temperature_span_c` (null when unknown).
void addVerdictJson(nlohmann::json& j, const PosesVerdict& verdict, const GravitySetting& gravity);

/// A 3×3 matrix as rows, and a vector as an array.
nlohmann::json toJson(const Mat3& m);
nlohmann::json toJson(const Vec3& v);

}  // namespace icocal
