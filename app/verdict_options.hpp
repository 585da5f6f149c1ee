// The options and the verdict output that `icocal calibrate` and `icocal fit` share: the model
// (--model), local gravity (--gravity, --latitude, --altitude), the per-pose model error
// (--pose-error), and the verdict in words.
#pragma once

#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

#include "core/capture/session.hpp"
#include "core/files/calibrate_run.hpp"
#include "core/model/fit.hpp"
#include "core/model/gravity.hpp"

namespace icocal::cli {

// The options themselves and their checking are core's (core/files/calibrate_run.hpp), shared
// with the Python module.
using VerdictArgs = VerdictFlags;

/// Registers --model, --gravity, --latitude, --altitude and --pose-error on a subcommand.
void addVerdictOptions(CLI::App* cmd, VerdictArgs& args);

/// Model, gravity, temperature span and the verdict with its reasons, as text.
void printVerdict(const FitResult& fit, const PosesVerdict& verdict, const GravitySetting& gravity);

}  // namespace icocal::cli
