// The desktop app: a GLFW window with an OpenGL 3.3 core context, Dear ImGui panels, and the
// headless modes the tests and docs use (--screenshot, --bench-frames).
#pragma once

#include "ui/control/app_options.hpp"

namespace icocal::ui {

/// Runs the app; returns the process exit status (0 on success, 1 with a message on stderr).
int runApp(const AppOptions& options);

}  // namespace icocal::ui
