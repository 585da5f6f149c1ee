// The one state of the app, passed by reference to every panel each frame. Panels read it
// and record requests; the CaptureController carries the requests out after the panels.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/capture/session.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/report.hpp"
#include "ui/control/shortcuts.hpp"
#include "ui/desktop/layout.hpp"
#include "ui/desktop/settings.hpp"
#include "ui/scene/heat_map.hpp"
#include "ui/scene/held_sensor.hpp"
#include "ui/scene/sphere_model.hpp"

namespace icocal::ui {

/// Something the user asked for, with its argument when it has one.
struct Request {
  Action action;
  std::string text;  ///< kConnect: spec; kStartRecording/kExport/kLoadCalibration: path
  int index = -1;    ///< kRetake: target; kExport: ExportFormat
};

/// A source the Device panel offers.
struct SourceChoice {
  std::string spec;   ///< what openSource() takes
  std::string label;  ///< "simulated ADXL345", "μ-IMU HID 1209:a345 (SN0001)"
  std::string note;   ///< why it cannot be used, or "" when it can
  /// What the device said of itself (an Axivity: serial, ID, battery, clock, rate code, the
  /// recording on its drive), as label and value rows for the Device panel.
  std::vector<std::pair<std::string, std::string>> details;
  std::string recording_path;  ///< an Axivity's CWA-DATA.CWA on its mounted drive, or ""
};

/// Export → "Write to device": the calibration put in the connected Axivity's metadata.
struct DeviceWriteView {
  bool running = false;
  bool ok = false;
  std::string message;  ///< the outcome in plain words ("" before the first write)
};

/// The connected source as the Device panel shows it.
struct DeviceStatusView {
  bool connected = false;
  bool is_simulator = false;
  std::string spec;
  std::string name;
  std::string transport;
  std::string serial;
  std::string status = "closed";  ///< closed, open, streaming, disconnected, ended, failed
  std::string message;            ///< the source's last error, "" when all is well
  double nominal_rate_hz = 0.0;
  double measured_rate_hz = 0.0;  ///< from the timestamps of the last second
  std::uint64_t samples = 0;
  std::uint64_t dropped = 0;  ///< gaps + ring-buffer overflow
  std::uint64_t malformed = 0;
  std::uint64_t reconnects = 0;
  bool recording = false;
  std::string recording_path;
  std::size_t recorded = 0;
};

/// A session set aside (File → Recent sessions).
struct RecentSession {
  std::string path;
  std::string label;  ///< "ADXL345 (sim-1) · 7 poses · 2026-12-16 04:12"
};

/// A question the app asks before it does something that cannot be undone on a click.
struct Confirmation {
  std::string title;     ///< window title
  std::string question;  ///< what will happen, in plain words
  std::string yes;       ///< the button that does it
  Request on_yes;        ///< what is requested when the user says yes
};

/// A path typed by hand where the desktop has no file dialog (zenity or kdialog).
struct PathPrompt {
  std::string title;
  std::string path;                      ///< pre-filled
  Action action = Action::kOpenSession;  ///< requested with the path typed
  int index = -1;
};

/// Why live data is not live: "" while the source streams, else a short reason for the
/// greyed gauge, tilt table and device view.
inline std::string staleReason(const DeviceStatusView& d) {
  if (!d.connected) return "No sensor connected: connect one in the Device panel.";
  if (d.status == "ended") return "The recording has ended: these are its last values.";
  if (d.status == "disconnected") return "The sensor was unplugged: these are its last values.";
  if (d.status == "failed") return "The sensor stopped with an error (Device panel).";
  return "";
}

/// "Start from a recording": the read in progress, or the recording the session starts from.
struct RecordingView {
  bool running = false;
  double progress = 0.0;              ///< 0–1 while running
  std::string reading;                ///< the file being read
  std::string summary;                ///< what the session got from it ("" when none)
  std::vector<std::string> warnings;  ///< its own verdict's reasons, when it failed
};

/// Formats of the Export panel.
enum class ExportFormat { kCalibrationFile = 0, kCHeader = 1, kObservationsCsv = 2, kReport = 3 };

/// A calibration loaded from a file to check it live.
struct LoadedCalibration {
  std::string path;
  CalibrationFile file;
  double live_norm_g = NAN;          ///< |A| of the live reading under it (g)
  double live_uncalibrated_g = NAN;  ///< |V| of the same reading with nominal units only (g)
};

/// A 3D view's image to copy onto the window at rect before ImGui draws over it (a blit is
/// far cheaper than a textured quad on a software renderer).
struct ViewBlit {
  std::uint32_t framebuffer = 0;
  int width = 0, height = 0;  ///< image size (framebuffer pixels)
  Rect rect;                  ///< where, in window coordinates
};

/// The simulated sensor in the user's hand: what the device view's drag and the keys did this
/// frame (the controller turns the sensor after the panels are drawn).
struct HandInput {
  bool held = false;         ///< set by the controller: the simulator is connected and held by hand
  bool touring = false;      ///< set by the controller: the simulator plays its demo tour
  bool drag_begin = false;   ///< the drag started this frame
  bool drag_active = false;  ///< a drag is going on
  ViewPoint press, now;      ///< where it started and where the pointer is (window px)
  ViewPoint centre;          ///< the arcball: the live body's centre on screen…
  double radius = 0.0;       ///< …and its radius (px)
  Mat3 world_to_camera = Mat3::Identity();        ///< the device view's camera
  std::vector<std::pair<TurnKey, double>> turns;  ///< key presses this frame, step in degrees
  /// Set by the controller while held or touring: the simulator's true pose (body→world), which
  /// the device view draws so that a drag turns what the user sees.
  Eigen::Quaterniond pose = Eigen::Quaterniond::Identity();
};

/// Everything the panels read and the requests they make.
struct AppState {
  Settings settings;
  float scale = 1.0f;  ///< UI scale (monitor content scale or the setting)
  Layout layout;
  double time_s = 0.0;  ///< seconds since start

  SessionSnapshot snapshot;  ///< copied from the session each frame
  SensorIdentity device_identity;
  DeviceStatusView device;
  std::vector<SourceChoice> sources;
  std::uint64_t sources_revision = 0;  ///< changes each time the list is refreshed
  /// Why the last Connect failed, in plain words, with what can be opened now ("" when none).
  std::string connect_error;
  DeviceWriteView device_write;
  bool demo_tour = false;
  std::optional<LoadedCalibration> loaded;
  RecordingView recording;
  std::string export_message;  ///< result of the last save
  bool export_ok = false;
  std::string default_export_stem;  ///< device_serial_date
  std::string export_directory;     ///< where exports go unless the user chose another folder
  std::string export_path;          ///< the Export panel's path (Ctrl+S saves there)
  ExportFormat export_format = ExportFormat::kCalibrationFile;
  ReportRecord report_record;  ///< operator, asset number and notes printed on the report
  /// The local gravity in effect, from settings.gravity (the controller keeps it in step):
  /// Results shows it, every calibration file saved records it.
  GravitySetting gravity;
  bool show_gravity = false;               ///< the Local gravity window is open
  std::string last_saved_path;             ///< absolute path of the last file saved
  std::string chosen_path;                 ///< a path the file dialog gave for the Export panel…
  std::uint64_t chosen_path_revision = 0;  ///< …changed each time it gives one
  std::string verify_path;                 ///< pre-fills Verify (the calibration just saved)…
  std::uint64_t verify_path_revision = 0;  ///< …changed each time
  std::optional<PathPrompt> path_prompt;   ///< a typed-path window is open
  std::string load_message;                ///< why the last Load failed ("" when it did not)

  SphereModel sphere;
  HeatMap heat;                       ///< cached heat map of sphere.design
  std::uint64_t design_revision = 0;  ///< changes whenever sphere.design changes
  std::uint64_t heat_revision = ~std::uint64_t{0};

  HandInput hand;  ///< the held simulator's input this frame
  /// Named widgets' rectangles this frame (window px), for --trace and the layout tests.
  std::vector<std::pair<std::string, Rect>> probes;
  /// Named lines of text drawn this frame (the Results panel's gravity line), for --trace.
  std::vector<std::pair<std::string, std::string>> texts;
  std::vector<Request> requests;               ///< made this frame (shortcuts and buttons)
  std::vector<ViewBlit> view_blits;            ///< 3D images to copy onto the window this frame
  Rect sphere_image_rect;                      ///< where the sphere view drew its image (window px)
  std::optional<Confirmation> confirm;         ///< asked in a modal window, then cleared
  std::vector<RecentSession> recent_sessions;  ///< refreshed when the File menu opens
  bool show_help = false;
  bool show_guide = false;
  bool animating = false;  ///< a panel wants the next frame soon (drag, streaming)
  bool quit = false;       ///< leave the main loop (settings and session are kept)
  std::string notice;      ///< one-line message in the menu bar
  double notice_until_s = 0.0;

  /// Asks for an action (carried out after the panels are drawn).
  void request(Action a, std::string text = {}, int index = -1) {
    requests.push_back({a, std::move(text), index});
  }
  /// Shows a message in the menu bar for a few seconds.
  void say(std::string message, double seconds = 6.0) {
    notice = std::move(message);
    notice_until_s = time_s + seconds;
  }
  /// Heat map of the current design, recomputed only when the design changed.
  const HeatMap& heatMap() {
    if (heat_revision != design_revision) {
      heat = heatMapFor(sphere.design);
      heat_revision = design_revision;
    }
    return heat;
  }
};

}  // namespace icocal::ui
