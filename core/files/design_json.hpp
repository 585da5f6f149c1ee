// The JSON form of the icosahedron design, `icocal design --json` and `icocal.design()`.
#pragma once

#include <nlohmann/json.hpp>

namespace icocal {

/// `targets` (12 unit vectors), `tilt_deg` (their tilt angles), `moment_inverse` (9×9 rows,
/// order v1 v2 v3 v1² v2² v3² v1v2 v1v3 v2v3), `det_moment`, `max_prediction_variance`,
/// `g_efficiency`, `d_efficiency`.
nlohmann::json icosahedronDesignToJson();

}  // namespace icocal
