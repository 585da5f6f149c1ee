// The app with an Axivity AX3 on its cable, under umockdev (run by umockdev-wrapper): the AX3
// in emulated sysfs (tests/device/ax3_umockdev.hpp) with the emulated AX3 on its tty, its drive
// "mounted" by a mount table on disk at a real directory holding a real CWA-DATA.CWA (a day of a
// simulated wrist). The CaptureController and the panels (ImGui without a GPU) as the app runs
// them: the device list shows what the AX3 said and its recording; the app connects to it by
// itself; "Start from its recording" reads the drive's file; Export → Write to device refuses
// a temperature term, asks, writes beside the UI thread, reads back and says so, and streams
// again; a bad spec lists what can be opened, in the panel.
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include <imgui.h>

#include "ax3_umockdev.hpp"
#include "axivity_emulator.hpp"
#include "core/capture/free_living.hpp"
#include "core/files/axivity_key.hpp"
#include "core/files/cwa_writer.hpp"
#include "core/model/design.hpp"
#include "ui/control/capture_controller.hpp"
#include "ui/panels/panels.hpp"
#include "ui/render/theme.hpp"
#include "ui/scene/renderer.hpp"
#include "umockdev_testbed.hpp"

namespace icocal::ui {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class NoRenderer final : public Renderer {
 public:
  RenderedImage renderSphere(const SphereScene&, const OrbitCamera&, int w, int h) override {
    return {1, 11, w, h};
  }
  RenderedImage renderDevice(const DeviceScene&, int w, int h) override { return {2, 12, w, h}; }
};

bool hasProbe(const AppState& s, const std::string& name) {
  for (const auto& [n, r] : s.probes)
    if (n == name) return true;
  return false;
}

std::string detail(const SourceChoice& c, const std::string& label) {
  for (const auto& [l, v] : c.details)
    if (l == label) return v;
  return "(none)";
}

class UmockdevAxivityApp : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!icocal::testing::inMockEnvironment()) GTEST_SKIP();
    ASSERT_TRUE(bed_.addFromString(icocal::testing::ax3Description()));
    icocal::testing::AxivityEmulatorOptions o;
    o.adopt_master_fd = umockdev_testbed_get_dev_fd(bed_.get(), "/dev/ttyACM0");
    ASSERT_GE(o.adopt_master_fd, 0);
    o.adopt_port = "/dev/ttyACM0";
    o.metadata = "_sc=Clinic%20A&_se=left%20wrist";
    o.fixed_counts = std::array<int, 6>{3, -5, 256, 0, 0, 0};
    device_ = std::make_unique<icocal::testing::AxivityEmulator>(o);

    dir_ = fs::temp_directory_path() / ("icocal-ui-ax3-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    mount_ = dir_ / "media/AX3";
    fs::create_directories(mount_);
    const std::string table = (dir_ / "mounts").string();
    icocal::testing::writeAx3MountTable(table, mount_);
    ::setenv("ICOCAL_MOUNT_TABLE", table.c_str(), 1);

    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = ImVec2(1280, 800);
    io.DeltaTime = 1.0f / 60.0f;
    applyTheme(1.0f);
    loadFonts(1.0f);
    unsigned char* pixels = nullptr;
    int tw = 0, th = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &tw, &th);
    io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(1));
    panels_ = makePanels(renderer_);
  }
  void TearDown() override {
    panels_.clear();
    if (ImGui::GetCurrentContext()) ImGui::DestroyContext();
    ::unsetenv("ICOCAL_MOUNT_TABLE");
    device_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// The drive's recording: a day of a simulated wrist at 12.5 Hz, by icocal's .cwa writer.
  void writeRecording() {
    FreeLivingOptions fo;
    fo.days = 1.0;
    fo.rate_hz = 12.5;
    fo.seed = 5;
    FreeLivingSimulator sim(FreeLivingSimulator::randomTruth(5), fo);
    CwaWriterOptions w;
    w.rate_hz = fo.rate_hz;
    w.range_g = fo.range_g;
    auto writer = CwaWriter::create((mount_ / "CWA-DATA.CWA").string(), w);
    ASSERT_TRUE(writer.ok()) << writer.error().message;
    Sample s;
    while (sim.next(s)) ASSERT_TRUE((*writer)->add(s).ok());
    ASSERT_TRUE((*writer)->close().ok());
  }
  /// One frame as App::frame() runs it, without GL.
  void frame(AppState& s, CaptureController& c) {
    c.update(s);
    ImGui::NewFrame();
    s.probes.clear();
    s.layout = computeLayout(1280, 800, ImGui::GetFrameHeight(), 1.0f, s.settings);
    for (auto& p : panels_) p->draw(s);
    c.apply(s);
    ImGui::Render();
    s.view_blits.clear();
  }
  /// Frames until `done` or 60 s.
  template <class Done>
  bool frames(AppState& s, CaptureController& c, Done done) {
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < end) {
      frame(s, c);
      if (done()) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  icocal::testing::Testbed bed_;
  std::unique_ptr<icocal::testing::AxivityEmulator> device_;
  fs::path dir_, mount_;
  NoRenderer renderer_;
  std::vector<std::unique_ptr<Panel>> panels_;
};

TEST_F(UmockdevAxivityApp, ListsItStartsFromItsRecordingAndWritesTheCalibrationBack) {
  writeRecording();
  AppOptions options;
  options.ephemeral = true;  // no --source: the app takes the first device it can use
  AppState s;
  s.settings.first_run_guide_done = true;
  CaptureController c(options, s);
  ASSERT_TRUE(c.start(s).ok()) << s.notice;
  EXPECT_EQ(s.device.spec, "axivity:CWA40123");
  ASSERT_TRUE(s.device.connected);

  // The device list: what it said of itself and the recording on its drive.
  auto ax3 = [&]() -> const SourceChoice* {
    for (const SourceChoice& choice : s.sources)
      if (choice.spec == "axivity:CWA40123") return &choice;
    return nullptr;
  };
  ASSERT_NE(ax3(), nullptr);
  EXPECT_EQ(ax3()->note, "");
  EXPECT_EQ(detail(*ax3(), "Serial"), "CWA40123");
  EXPECT_EQ(detail(*ax3(), "ID"), "CWA,17,45,40123");
  EXPECT_EQ(detail(*ax3(), "Battery"), "98 % (4160 mV), charged");
  EXPECT_EQ(detail(*ax3(), "Clock"), "2026-12-16,05:00:00");
  EXPECT_EQ(detail(*ax3(), "Rate code"),
            "138 (100 Hz, \xc2\xb1"
            "4 g)");
  const std::string recording = detail(*ax3(), "Recording");
  EXPECT_NE(recording.find(", 24.0 h, "), std::string::npos) << recording;
  EXPECT_NE(recording.find(" MB"), std::string::npos) << recording;
  EXPECT_EQ(ax3()->recording_path, (mount_ / "CWA-DATA.CWA").string());
  // Listed again, beside the UI thread, while connected (its port is ours now): still what it
  // said, not "held by another program".
  const std::uint64_t listed = s.sources_revision;
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (s.sources_revision == listed && std::chrono::steady_clock::now() < until) {
    c.poll(s);
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_NE(s.sources_revision, listed) << "the list was not refreshed";
  ASSERT_NE(ax3(), nullptr);
  EXPECT_EQ(ax3()->note, "");
  EXPECT_EQ(detail(*ax3(), "Battery"), "98 % (4160 mV), charged");
  ASSERT_TRUE(frames(s, c, [&] { return s.device.status == "streaming" && s.device.samples > 5; }))
      << s.device.status << " " << s.device.message;
  EXPECT_TRUE(hasProbe(s, "device_start_from_recording"));
  EXPECT_TRUE(hasProbe(s, "export_write_device"));

  // Start from its recording (what the Device panel's button requests).
  s.request(Action::kStartFromRecording, ax3()->recording_path);
  ASSERT_TRUE(frames(s, c, [&] { return !s.recording.running && !s.recording.summary.empty(); }))
      << s.notice;
  ASSERT_TRUE(c.session().recording().has_value());
  EXPECT_TRUE(s.snapshot.fit.has_value());
  // Its fit has a temperature term, which the device's key cannot carry: refused, unasked.
  s.request(Action::kWriteToDevice, s.device.spec);
  frame(s, c);
  EXPECT_FALSE(s.confirm.has_value());
  EXPECT_FALSE(s.device_write.ok);
  EXPECT_NE(s.device_write.message.find("temperature term"), std::string::npos)
      << s.device_write.message;
  EXPECT_FALSE(device_->received("ANNOTATE00="));

  // The desk poses alone: 12 of them, 1 mg per-pose error, A = S (V + O) with a known S and O.
  s.request(Action::kForgetRecording);
  frame(s, c);
  Calibration truth;
  truth.S << 1.011, 0.003, -0.002, 0.003, 0.989, 0.001, -0.002, 0.001, 1.006;
  truth.O = Vec3(0.018, -0.024, 0.031);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> mg(0.0, 0.001);
  for (int k = 0; k < kTargetCount; ++k) {
    Observation o;
    o.mean =
        truth.S.inverse() * icosahedronTargets()[k] - truth.O + Vec3(mg(rng), mg(rng), mg(rng));
    o.covariance = Mat3::Identity() * (0.003 * 0.003 / 200.0);
    o.samples = 200;
    o.t_start = 1000.0 + 10.0 * k;
    o.t_end = o.t_start + 2.0;
    o.target = k;
    ASSERT_TRUE(c.session().addObservation(o).ok());
  }
  frame(s, c);
  ASSERT_TRUE(s.snapshot.fit.has_value());
  ASSERT_TRUE(s.snapshot.verdict.good_enough);

  // Write to device: asked first, then written beside the UI thread, read back, said.
  s.request(Action::kWriteToDevice, s.device.spec);
  frame(s, c);
  ASSERT_TRUE(s.confirm.has_value());
  EXPECT_EQ(s.confirm->yes, "Write to device");
  EXPECT_NE(s.confirm->question.find("every other key there stays"), std::string::npos);
  EXPECT_FALSE(device_->received("ANNOTATE00="));  // nothing before the answer
  s.requests.push_back(s.confirm->on_yes);
  s.confirm.reset();
  ASSERT_TRUE(frames(s, c, [&] { return !s.device_write.running; }));
  EXPECT_TRUE(s.device_write.ok) << s.device_write.message;
  EXPECT_NE(s.device_write.message.find("read back"), std::string::npos) << s.device_write.message;
  EXPECT_NE(s.device_write.message.find("every other key as before"), std::string::npos);
  frame(s, c);
  EXPECT_TRUE(hasProbe(s, "export_write_device_message"));
  const std::string metadata = device_->metadata();
  EXPECT_EQ(metadata.substr(0, 32), "_sc=Clinic%20A&_se=left%20wrist&");
  auto key = findIcocalKey(parseUrlMetadata(metadata));
  ASSERT_TRUE(key.ok()) << key.error().message;
  EXPECT_LT((key->calibration.S - s.snapshot.fit->calibration.S).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((key->calibration.O - s.snapshot.fit->calibration.O).cwiseAbs().maxCoeff(), 1e-6);
  // Streaming again, the rate code it had restored, nothing that rewrites or erases the drive.
  ASSERT_TRUE(frames(s, c, [&] { return s.device.status == "streaming"; })) << s.device.message;
  EXPECT_EQ(s.device.spec, "axivity:CWA40123");
  EXPECT_FALSE(device_->received("COMMIT"));
  EXPECT_FALSE(device_->received("FORMAT"));
}

TEST_F(UmockdevAxivityApp, ABadSpecListsWhatCanBeOpenedInThePanel) {
  AppOptions options;
  options.ephemeral = true;
  options.source = "none";
  AppState s;
  s.settings.first_run_guide_done = true;
  CaptureController c(options, s);
  ASSERT_TRUE(c.start(s).ok());
  s.request(Action::kConnect, "axivity:/dev/ttyICOCAL_NOPE");
  frame(s, c);
  const std::string& e = s.connect_error;
  EXPECT_NE(e.find("Could not connect to axivity:/dev/ttyICOCAL_NOPE: the serial port"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("plugged in?"), std::string::npos) << e;
  EXPECT_EQ(e.find("icocal devices"), std::string::npos) << e;
  EXPECT_NE(e.find("What can be opened now"), std::string::npos) << e;
  EXPECT_NE(e.find("Axivity AX3 CWA40123 \xe2\x80\x94 axivity:CWA40123"), std::string::npos) << e;
  EXPECT_NE(e.find("simulated ADXL345 \xe2\x80\x94 sim"), std::string::npos) << e;
  frame(s, c);
  EXPECT_TRUE(hasProbe(s, "device_connect_error"));
  // A good one clears it.
  s.request(Action::kConnect, "axivity:CWA40123");
  ASSERT_TRUE(frames(s, c, [&] { return s.device.status == "streaming"; }));
  EXPECT_EQ(s.connect_error, "");
  // A bad spec typed while a device streams leaves it streaming (closed and reopened only
  // because the new one might have been the same port by another name).
  s.request(Action::kConnect, "axivity:/dev/ttyICOCAL_NOPE");
  frame(s, c);
  EXPECT_NE(s.connect_error.find("\nStill connected to axivity:CWA40123."), std::string::npos)
      << s.connect_error;
  EXPECT_EQ(s.device.spec, "axivity:CWA40123");
  ASSERT_TRUE(frames(s, c, [&] { return s.device.status == "streaming"; })) << s.device.message;
  // A mistyped spec does not even touch it; nor does a bad one while on the simulator.
  s.request(Action::kConnect, "hdi:04d8:0057");
  frame(s, c);
  EXPECT_NE(s.connect_error.find("Still connected to axivity:CWA40123."), std::string::npos)
      << s.connect_error;
  EXPECT_EQ(s.device.spec, "axivity:CWA40123");
  EXPECT_EQ(s.device.status, "streaming");
  s.request(Action::kConnect, "sim");
  ASSERT_TRUE(frames(s, c, [&] { return s.device.status == "streaming"; }));
  s.request(Action::kConnect, "serial:/dev/ttyICOCAL_NOPE");
  frame(s, c);
  EXPECT_NE(s.connect_error.find("ttyICOCAL_NOPE"), std::string::npos) << s.connect_error;
  EXPECT_EQ(s.device.spec, "sim");
  EXPECT_EQ(s.device.status, "streaming");
}

}  // namespace
}  // namespace icocal::ui
