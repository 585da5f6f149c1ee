// Export → Write to device: the session's calibration into the connected Axivity's metadata
// (`icocal send`'s path), asked first. The source is closed (the port is the device's one line,
// and closing restores its rate code), the write and its read-back run beside the UI thread, and
// the controller connects the device again when poll() hands its spec back.
#pragma once

#include <future>
#include <optional>
#include <string>

#include "core/capture/session.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_state.hpp"
#include "ui/control/source_link.hpp"

namespace icocal::ui {

/// One write at a time.
class DeviceWrite {
 public:
  /// Carries out Action::kWriteToDevice: refuses what cannot or should not be written (not an
  /// Axivity, no calibration yet, one that is not good enough), asks first (r.index != 1), then
  /// disconnects `link` and starts the write. The outcome goes to state.device_write.
  void request(const Request& r, Session& session, SourceLink& link, AppState& state);
  /// A write is under way (the device list is not refreshed meanwhile: it needs the port).
  bool running() const { return write_.valid(); }
  /// Once the write has ended: its outcome in state.device_write, and the spec of the device to
  /// connect again. Nothing while it runs or when none was started.
  std::optional<std::string> poll(AppState& state);

 private:
  std::future<Result<std::string>> write_;
  std::string spec_;  ///< the device written to
};

}  // namespace icocal::ui
