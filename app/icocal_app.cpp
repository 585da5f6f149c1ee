// icocal-app: the guided calibration desktop app. Parses options and runs the app.
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "ui/app.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"icocal-app: guided accelerometer calibration with the icosahedron design"};
  cli.set_version_flag("--version", ICOCAL_VERSION);
  icocal::ui::AppOptions o;
  std::string size;
  cli.add_option(
      "--source", o.source,
      "source to open: sim, sim:SEED, replay:FILE, hid:VID:PID, usb:VID:PID, serial:PORT");
  cli.add_option("--screenshot", o.screenshot_path, "render, write this PNG and exit");
  cli.add_option("--size", size, "window size WxH for --screenshot and --bench-frames")
      ->default_str("1280x800");
  cli.add_option("--frames", o.frames, "frames to run before the screenshot (default: automatic)")
      ->check(CLI::NonNegativeNumber);
  cli.add_flag("--demo-tour", o.demo_tour,
               "the simulator tours the 12 targets, fast-forwarded; the app captures them");
  cli.add_option("--bench-frames", o.bench_frames, "run N frames, print frame-time statistics")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--profile", o.profile,
                 "device profile (name or .json file) for the devices opened, instead of the one "
                 "matching their USB ids");
  double sim_pose_error_mg = icocal::SimulatedSensor::kMemsPoseErrorG * 1e3;
  cli.add_option("--sim-pose-error", sim_pose_error_mg,
                 "simulator (--source sim, --demo-tour): per-hold model error, mg rms per axis, "
                 "redrawn at each new hold (default 2, a MEMS part; 0: the ideal model)")
      ->check(CLI::Range(0.0, 50.0));
  cli.add_option("--sim-noise-correlation", o.sim_noise_correlation_s,
                 "simulator: correlation time of its AR(1) noise, s (default 0.1, a hand-held "
                 "hold; 0: white)")
      ->check(CLI::Range(0.0, 10.0));
  cli.add_option("--shader-dir", o.shader_dir, "read the GLSL shaders from this directory");
  cli.add_option("--config-dir", o.config_dir, "settings directory (default: XDG config dir)");
  cli.add_flag("--ephemeral", o.ephemeral, "neither read nor write settings");
  cli.add_option("--journal", o.journal, "session journal to reopen or create");
  cli.add_option("--idle-report", o.idle_report_s,
                 "idle S seconds with nothing changing, print the CPU time used, exit")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--msaa", o.msaa_samples, "multisampling of the 3D views: 1 (off), 2, 4 or 8")
      ->check(CLI::IsMember({1, 2, 4, 8}));
  cli.add_flag("--trace", o.trace,
               "print notices, captures and the rectangles of named widgets to stdout (tests)");
  cli.add_option("--shot-dir", o.shot_dir, "on SIGUSR1, write the next frame to DIR/shot-N.png");
  cli.add_option("--sim-speed", o.sim_speed,
                 "the simulator's stream time runs this many times faster than the clock (tests)")
      ->check(CLI::Range(0.25, 16.0));
  cli.add_option("--layout-report", o.layout_report,
                 "with --screenshot: write what text is cut or overlaps in the last frame");
  CLI11_PARSE(cli, argc, argv);
  o.sim_pose_error_g = sim_pose_error_mg / 1e3;
  if (!size.empty()) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 320 || h < 240 ||
        w > 8192 || h > 8192) {
      std::fprintf(stderr, "icocal-app: --size %s: expected WxH, e.g. 1280x800 (320x240 or more)\n",
                   size.c_str());
      return 2;
    }
    o.width = w;
    o.height = h;
  }
  if (!o.screenshot_path.empty() || o.bench_frames > 0) o.ephemeral = true;
  return icocal::ui::runApp(o);
}
