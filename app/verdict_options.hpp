// The options and the verdict output that `icocal calibrate` and `icocal fit` share: the model
// (--model), local gravity (--gravity, --latitude, --altitude), the per-pose model error
// (--pose-error), and the verdict in words.
#pragma once

#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

#include "core/capture/session.hpp"
#include "core/model/fit.hpp"
#include "core/model/gravity.hpp"

namespace icocal::cli {

struct VerdictArgs {
  std::string model = "auto";
  double gravity_m_s2 = NAN;
  double latitude_deg = NAN;
  double altitude_m = 0.0;
  double pose_error_mg = NAN;  ///< NaN: not given (the sensor's profile, else 2 mg)
};

/// The per-pose model error a run used, and where it came from (for the text and JSON).
struct PoseErrorSetting {
  double g = kDefaultPoseModelErrorG;
  std::string source = "default for a MEMS part";
};

/// Registers --model, --gravity, --latitude, --altitude and --pose-error on a subcommand.
void addVerdictOptions(CLI::App* cmd, VerdictArgs& args);

/// Checks the options and puts the model and the per-pose error into `fit`; the gravity
/// setting they give. The per-pose error is --pose-error, else `profile_pose_error_g` (a
/// recording's `# pose_error_mg:`, from its device profile) when finite, else 2 mg; `used`,
/// when given, says which. An error names the option and what to do.
Result<GravitySetting> applyVerdictOptions(const VerdictArgs& args, FitOptions& fit,
                                           double profile_pose_error_g = NAN,
                                           PoseErrorSetting* used = nullptr);

/// Model, gravity, temperature span and the verdict with its reasons, as text.
void printVerdict(const FitResult& fit, const PosesVerdict& verdict, const GravitySetting& gravity);

}  // namespace icocal::cli
