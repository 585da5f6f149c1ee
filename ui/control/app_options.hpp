// How the app is run: icocal-app's command line, read by the window (ui/app.cpp) and by the
// capture controller (which source to open, the journal, the demo tour's speed).
#pragma once

#include <string>

#include "core/capture/simulator.hpp"

namespace icocal::ui {

/// How the app is run (from icocal-app's command line).
struct AppOptions {
  std::string source = "";      ///< source spec to open at start; empty: the last used / sim
  std::string profile;          ///< device profile (name or file) for the devices opened
  std::string screenshot_path;  ///< non-empty: render, write this PNG, exit
  int width = 1280;             ///< window size (px) for --screenshot/--bench-frames
  int height = 800;
  int frames = 0;              ///< frames to run before the screenshot; 0: automatic
  bool demo_tour = false;      ///< simulator tours the 12 targets, fast-forwarded
  int bench_frames = 0;        ///< non-zero: run this many frames, print statistics, exit
  std::string shader_dir;      ///< read shaders from here instead of the embedded copies
  std::string config_dir;      ///< settings directory; empty: XDG config directory
  bool ephemeral = false;      ///< neither read nor write settings (tests, screenshots)
  std::string journal;         ///< session journal to reopen (or create)
  double idle_report_s = 0.0;  ///< >0: idle that long with nothing changing, print CPU use, exit
  int demo_samples_per_frame = 0;  ///< demo tour speed; 0: 50 headless, 8 interactive
  int msaa_samples = 4;            ///< multisampling of the 3D views (1 = off)
  bool trace = false;         ///< print notices, named widget rectangles and captures to stdout
  std::string shot_dir;       ///< SIGUSR1 writes the next frame to DIR/shot-N.png
  std::string layout_report;  ///< with --screenshot: check the last frame's text (layout_check)
  /// The built-in simulator (`--source sim` and the demo tour): per-hold model error (g rms per
  /// axis) and the correlation time of its noise (s); a MEMS part's by default, 0: ideal.
  double sim_pose_error_g = SimulatedSensor::kMemsPoseErrorG;
  double sim_noise_correlation_s = SimulatedSensor::kMemsNoiseCorrelationS;
  /// The simulator's stream time runs this many times faster than the clock: the end-to-end
  /// test's scripted users hold each pose 2 s of stream time in a quarter of that.
  double sim_speed = 1.0;
};

}  // namespace icocal::ui
