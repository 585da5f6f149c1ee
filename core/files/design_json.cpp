#include "core/files/design_json.hpp"

#include "core/files/fit_json.hpp"
#include "core/model/design.hpp"

namespace icocal {

nlohmann::json icosahedronDesignToJson() {
  const auto& targets = icosahedronTargets();
  const DesignMetrics m = evaluateDesign(targets);
  nlohmann::json j;
  j["targets"] = nlohmann::json::array();
  j["tilt_deg"] = nlohmann::json::array();
  for (const Vec3& t : targets) {
    j["targets"].push_back(toJson(t));
    j["tilt_deg"].push_back(toJson(tiltAnglesDeg(t)));
  }
  j["moment_inverse"] = nlohmann::json::array();
  for (int i = 0; i < 9; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int k = 0; k < 9; ++k) row.push_back(m.moment_inverse(i, k));
    j["moment_inverse"].push_back(row);
  }
  j["det_moment"] = m.det_moment;
  j["max_prediction_variance"] = m.max_prediction_variance;
  j["g_efficiency"] = m.g_efficiency;
  j["d_efficiency"] = m.d_efficiency;
  return j;
}

}  // namespace icocal
