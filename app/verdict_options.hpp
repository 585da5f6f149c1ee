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
  double pose_error_mg = kDefaultPoseModelErrorG * 1000.0;
};

/// Registers --model, --gravity, --latitude, --altitude and --pose-error on a subcommand.
void addVerdictOptions(CLI::App* cmd, VerdictArgs& args);

/// Checks the options and puts the model and the per-pose error into `fit`; the gravity
/// setting they give. An error names the option and what to do.
Result<GravitySetting> applyVerdictOptions(const VerdictArgs& args, FitOptions& fit);

/// Model, gravity, temperature span and the verdict with its reasons, as text.
void printVerdict(const FitResult& fit, const PosesVerdict& verdict, const GravitySetting& gravity);

}  // namespace icocal::cli
