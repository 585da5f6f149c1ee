// ProfiledSource: what the HID and USB sources share (see profiled_source.hpp).
#include "device/profiled_source.hpp"

#include <cstdio>
#include <thread>
#include <utility>

namespace icocal::detail {

std::string hexIds(std::uint16_t vid, std::uint16_t pid) {
  char ids[16];
  std::snprintf(ids, sizeof ids, "%04x:%04x", vid, pid);
  return ids;
}

ProfiledSource::ProfiledSource(Transport transport, std::uint16_t vid, std::uint16_t pid,
                               std::string serial, std::string kind, const SourceOptions& options)
    : ImuSource(options), want_serial_(std::move(serial)), kind_(std::move(kind)) {
  info_.transport = transport;
  info_.vid = vid;
  info_.pid = pid;
  info_.serial = want_serial_;
  info_.name = kind_ + " " + hexIds(vid, pid);
}

Status ProfiledSource::open() {
  auto profile = resolveProfile(options_, info_.transport, info_.vid, info_.pid);
  if (!profile) {
    setStatus(ConnectionStatus::Closed, profile.error().message);
    return profile.error();
  }
  profile_ = std::move(profile).value();
  if (!deviceOpen()) {
    Status opened = openDevice();
    if (!opened) {
      setStatus(ConnectionStatus::Closed, opened.error().message);
      return opened;
    }
  }
  // The same device from now on: same serial when it has one.
  if (!info_.serial.empty()) want_serial_ = info_.serial;
  profile_.describe(info_);
  parser_.emplace(profile_.report, profile_.rate_hz, profile_.inputUnits());
  frames_.resize(parser_->maxFrames());
  afterOpen();
  setStatus(ConnectionStatus::Open);
  return Ok{};
}

Status ProfiledSource::beginStreaming() {
  if (!deviceOpen()) {  // stop() had to close it (transfers that never completed)
    Status reopened = openDevice();
    if (!reopened) return reopened;
  }
  started_ = Clock::now();
  parser_->reanchor(/*flag_gap=*/false);
  return sendCommands(profile_.start, "start");
}

void ProfiledSource::endStreaming() {
  if (deviceOpen()) (void)sendCommands(profile_.stop, "stop");
}

Status ProfiledSource::sendCommands(const std::vector<DeviceCommand>& commands, const char* what) {
  for (const DeviceCommand& c : commands) {
    Status sent = sendCommand(c);
    if (!sent) {
      return Error{std::string("cannot send the ") + what + " command to " + info_.path + ": " +
                   sent.error().message};
    }
    if (c.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(c.delay_ms));
  }
  return Ok{};
}

void ProfiledSource::deliver(std::span<const std::uint8_t> report) {
  const ReportOutcome r = parser_->parse(report, hostTime(), frames_.data());
  if (r.malformed) {
    countMalformed();
    return;
  }
  if (r.lost > 0) countGap(r.lost);
  for (std::size_t k = 0; k < r.frames; ++k) publish(frames_[k]);
}

void ProfiledSource::disconnected(const std::string& why) {
  closeDevice();
  setStatus(ConnectionStatus::Disconnected, kind_ + " " + hexIds(info_.vid, info_.pid) +
                                                " unplugged: " + why +
                                                "; it will be reopened when it comes back");
}

void ProfiledSource::reconnect(const std::stop_token& stop) {
  if (!waitBeforeReopen(stop)) return;
  if (!openDevice()) return;
  if (!sendCommands(profile_.start, "start")) {
    closeDevice();
    return;
  }
  // The device restarts its counter and the outage took host time: the next report is timed
  // by the host clock, not by the old frame index, and its first sample flags the gap.
  parser_->reanchor(/*flag_gap=*/true);
  countReconnect();
  setStatus(ConnectionStatus::Streaming);
}

}  // namespace icocal::detail
