#include "ui/control/device_write.hpp"

#include <chrono>

#include "core/files/export.hpp"
#include "ui/control/export_actions.hpp"

#ifdef ICOCAL_UI_WITH_DEVICES
#include "device/axivity.hpp"
#endif

namespace icocal::ui {

namespace {

// The session's calibration when it may go into the device at `spec`; otherwise why not, in
// the words the Export panel shows.
Result<CalibrationFile> writable(const std::string& spec, Session& session,
                                 const GravitySetting& gravity) {
  if (spec.rfind("axivity:", 0) != 0)
    return Error{
        "Only an Axivity AX3 or AX6 keeps a calibration: connect one in the Device panel."};
  auto file = sessionCalibrationFile(session, gravity);
  if (!file) return Error{"Nothing to write yet: " + file.error().message + "."};
  if (auto value = icocalKeyValueFor(*file, "The session's calibration"); !value)
    return Error{"Not written: " + value.error().message + "."};
  const SessionSnapshot& snap = session.snapshot();
  if (snap.verdict.good_enough) return file;
  std::string why;
  for (const std::string& reason : snap.verdict.reasons) why += (why.empty() ? "" : "; ") + reason;
  return Error{"Not written: the calibration is not good enough yet" +
               (why.empty() ? std::string(".") : " (" + why + ").") +
               " A device should carry only a calibration that passed."};
}

}  // namespace

void DeviceWrite::request(const Request& r, Session& session, SourceLink& link, AppState& state) {
  DeviceWriteView& view = state.device_write;
  if (write_.valid()) return;  // one write at a time
  const std::string spec = r.text.empty() ? state.device.spec : r.text;
  auto file = writable(spec, session, state.gravity);
  if (!file) {
    view = {false, false, file.error().message};
    return;
  }
  if (r.index != 1) {
    state.confirm = Confirmation{
        "Write the calibration to the device?",
        "The calibration of this session (S and O) goes into the metadata of " + state.device.name +
            " as one key, _icocal; every other key there stays as it is. The device stops "
            "streaming while it is written and read back, then streams again. Its next "
            "recording's header will carry the key.",
        "Write to device", Request{Action::kWriteToDevice, spec, 1}};
    return;
  }
#ifdef ICOCAL_UI_WITH_DEVICES
  link.waitForListing();  // it may have the port open
  link.disconnect(state);
  spec_ = spec;
  const Calibration calibration = file->calibration();
  std::string date;
  for (const char ch : file->created)
    if (ch >= '0' && ch <= '9' && date.size() < 8) date += ch;
  const std::string target = spec.substr(8);
  view = {true, false, "Writing to the device\xe2\x80\xa6"};
  write_ = std::async(std::launch::async, [target, calibration, date]() -> Result<std::string> {
    auto sent = axivity::sendCalibration(target, calibration, date);
    if (!sent) return sent.error();
    return "Written to " + std::string(sent->identity.ax6() ? "AX6 " : "AX3 ") +
           sent->identity.device_id +
           " and read back: its metadata now carries the calibration of " + date.substr(0, 4) +
           "-" + date.substr(4, 2) + "-" + date.substr(6, 2) + ", and every other key as before (" +
           std::to_string(sent->after.size()) + " of 448 characters used).";
  });
#else
  static_cast<void>(link);
  view = {false, false, "This build has no device support: nothing can be written."};
#endif
}

std::optional<std::string> DeviceWrite::poll(AppState& state) {
  if (!write_.valid()) return std::nullopt;
  state.animating = true;
  if (write_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return std::nullopt;
  Result<std::string> outcome = write_.get();
  DeviceWriteView& view = state.device_write;
  view.running = false;
  view.ok = outcome.ok();
  view.message = outcome ? *outcome : "Not written: " + outcome.error().message;
  return spec_;
}

}  // namespace icocal::ui
