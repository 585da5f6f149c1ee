// ImuSource's thread and status machinery, spec parsing and enumeration.
#include "device/source.hpp"

#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <utility>

#include "device/factories.hpp"
#include "device/profile.hpp"

namespace icocal {

const char* transportName(Transport transport) {
  switch (transport) {
    case Transport::Sim:
      return "sim";
    case Transport::Replay:
      return "replay";
    case Transport::Hid:
      return "hid";
    case Transport::Usb:
      return "usb";
    case Transport::Serial:
      return "serial";
  }
  return "unknown";
}

const char* statusName(ConnectionStatus status) {
  switch (status) {
    case ConnectionStatus::Closed:
      return "closed";
    case ConnectionStatus::Open:
      return "open";
    case ConnectionStatus::Streaming:
      return "streaming";
    case ConnectionStatus::Disconnected:
      return "disconnected";
    case ConnectionStatus::Ended:
      return "ended";
    case ConnectionStatus::Failed:
      return "failed";
  }
  return "unknown";
}

SensorIdentity DeviceInfo::identity() const {
  SensorIdentity id;
  id.name = name;
  id.transport = transportName(transport);
  id.vid = vid;
  id.pid = pid;
  id.serial = serial;
  id.profile = profile;
  id.units = units;
  id.input = input;
  id.rate_hz = rate_hz;
  id.noise_g = noise_g;
  id.pose_error_g = pose_error_g;
  return id;
}

ImuSource::ImuSource(const SourceOptions& options)
    : options_(options), ring_(options.ring_capacity) {}

ImuSource::~ImuSource() {
  // Derived destructors call stop() so that the reader never outlives their members. Joining
  // here would be too late (the reader may be running code of a destroyed derived class), so
  // a missing stop() is a programmer's mistake that stops the program in every build.
  if (reader_.joinable()) {
    std::fputs(
        "icocal: an ImuSource was destroyed while its reader ran: the derived "
        "destructor must call stop() first\n",
        stderr);
    std::abort();
  }
}

Status ImuSource::start() {
  std::lock_guard control(control_mutex_);
  if (reader_.joinable()) return Ok{};
  const ConnectionStatus now = status();
  if (now == ConnectionStatus::Closed || now == ConnectionStatus::Failed) {
    return Error{"the source '" + info_.name + "' is not open: open it (and check the message " +
                 "it gave) before starting"};
  }
  Status begun = beginStreaming();
  if (!begun) {
    setStatus(ConnectionStatus::Failed, begun.error().message);
    return begun;
  }
  setStatus(ConnectionStatus::Streaming);
  reader_ = std::jthread([this](std::stop_token stop) { readerLoop(stop); });
  return Ok{};
}

void ImuSource::stop() {
  std::lock_guard control(control_mutex_);
  if (!reader_.joinable()) return;
  reader_.request_stop();
  reader_.join();
  endStreaming();
  const ConnectionStatus now = status();
  if (now == ConnectionStatus::Streaming) setStatus(ConnectionStatus::Open);
}

void ImuSource::waitForRoom(const std::stop_token& stop) const {
  while (ring_.size() + 1 >= ring_.capacity() && !stop.stop_requested()) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

bool ImuSource::waitForRescan(const std::stop_token& stop) const {
  const auto until = std::chrono::steady_clock::now() + options_.rescan_interval;
  while (std::chrono::steady_clock::now() < until && !stop.stop_requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return !stop.stop_requested();
}

SourceCounters ImuSource::counters() const {
  SourceCounters c;
  c.samples = samples_.load(std::memory_order_relaxed);
  c.dropped_gap = dropped_gap_.load(std::memory_order_relaxed);
  c.dropped_full = ring_.droppedFull();
  c.malformed = malformed_.load(std::memory_order_relaxed);
  c.reconnects = reconnects_.load(std::memory_order_relaxed);
  return c;
}

std::string ImuSource::statusMessage() const {
  std::lock_guard lock(message_mutex_);
  return message_;
}

void ImuSource::setStatus(ConnectionStatus status, std::string message) {
  {
    std::lock_guard lock(message_mutex_);
    message_ = std::move(message);
  }
  status_.store(status, std::memory_order_release);
}

namespace {

// Splits "a:b:c" at ':' (at most max_parts parts; the last takes the rest).
std::vector<std::string_view> splitColon(std::string_view s, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t colon = s.find(':');
    if (colon == std::string_view::npos) break;
    parts.push_back(s.substr(0, colon));
    s.remove_prefix(colon + 1);
  }
  parts.push_back(s);
  return parts;
}

bool parseHex16(std::string_view s, std::uint16_t& out) {
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) s.remove_prefix(2);
  if (s.empty() || s.size() > 4) return false;
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value, 16);
  if (ec != std::errc{} || end != s.data() + s.size()) return false;
  out = static_cast<std::uint16_t>(value);
  return true;
}

template <class Int>
bool parseDecimal(std::string_view s, Int& out) {
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && end == s.data() + s.size();
}

const char* kSpecHelp =
    "valid sources: sim, sim:SEED, replay:FILE, hid:VID:PID[:SERIAL], usb:VID:PID, "
    "serial:PORT[:BAUD], axivity[:SERIAL|:/dev/PORT] (VID and PID in hex, e.g. hid:1209:a345)";

Error badSpec(std::string_view spec, const std::string& what) {
  return Error{"source '" + std::string(spec) + "': " + what + "; " + kSpecHelp};
}

}  // namespace

Result<std::unique_ptr<ImuSource>> makeSource(std::string_view spec, const SourceOptions& options) {
  const std::size_t colon = spec.find(':');
  const std::string_view kind = spec.substr(0, colon);
  const std::string_view rest =
      colon == std::string_view::npos ? std::string_view{} : spec.substr(colon + 1);
  const bool has_rest = colon != std::string_view::npos;

  if (kind == "sim" || spec.empty()) {
    std::uint64_t seed = 1;
    if (has_rest && !parseDecimal(rest, seed)) return badSpec(spec, "the seed is not a number");
    return detail::makeSimSource(seed, options);
  }
  if (kind == "replay") {
    if (rest.empty()) return badSpec(spec, "no recording file given");
    return detail::makeReplaySource(std::string(rest), options);
  }
  if (kind == "hid" || kind == "usb") {
    const auto parts = splitColon(rest, kind == "hid" ? 3 : 2);
    std::uint16_t vid = 0, pid = 0;
    if (parts.size() < 2 || !parseHex16(parts[0], vid) || !parseHex16(parts[1], pid)) {
      return badSpec(spec, "expected VID:PID as two hex numbers");
    }
    if (kind == "usb") return detail::makeUsbSource(vid, pid, options);
    return detail::makeHidSource(vid, pid, parts.size() > 2 ? std::string(parts[2]) : "", options);
  }
  if (kind == "serial") {
    if (rest.empty()) return badSpec(spec, "no port given");
    std::string port(rest);
    int baud = 115200;
    const std::size_t last = port.rfind(':');
    if (last != std::string::npos) {
      int parsed = 0;
      if (!parseDecimal(std::string_view(port).substr(last + 1), parsed) || parsed <= 0) {
        return badSpec(spec, "the baud rate after the last ':' is not a positive number");
      }
      baud = parsed;
      port.resize(last);
    }
    return detail::makeSerialSource(port, baud, options);
  }
  if (kind == "axivity") return detail::makeAxivitySource(std::string(rest), options);
  return badSpec(spec, "unknown kind '" + std::string(kind) + "'");
}

Result<std::unique_ptr<ImuSource>> openSource(std::string_view spec, const SourceOptions& options) {
  auto made = makeSource(spec, options);
  if (!made) return made.error();
  std::unique_ptr<ImuSource> source = std::move(made).value();
  Status opened = source->open();
  if (!opened) return opened.error();
  return source;
}

std::vector<SourceEntry> enumerateSources(const SourceOptions& options) {
  return enumerateSources(loadProfiles(profileDirectory(options)), options);
}

std::vector<SourceEntry> enumerateSources(const ProfileSet& profiles,
                                          const SourceOptions& options) {
  std::vector<SourceEntry> entries;
  SourceEntry sim;
  sim.spec = "sim";
  sim.info.transport = Transport::Sim;
  sim.info.name = "simulated ADXL345";
  sim.info.rate_hz = options.sim_rate_hz;
  sim.matched = true;
  sim.note = "virtual sensor with known true calibration";
  entries.push_back(std::move(sim));
  detail::enumerateHid(profiles, entries);
  detail::enumerateUsb(profiles, entries);
  detail::enumerateSerial(profiles, entries);
  std::vector<SourceEntry> axivity;
  detail::enumerateAxivity(axivity);
  for (const SourceEntry& a : axivity) {  // its CDC port is listed as the Axivity device
    std::erase_if(entries, [&](const SourceEntry& e) {
      return e.info.transport == Transport::Serial && !a.info.path.empty() &&
             e.info.path == a.info.path;
    });
  }
  entries.insert(entries.end(), axivity.begin(), axivity.end());
  return entries;
}

namespace detail {

std::string permissionAdvice(const std::string& what) {
  return "no permission to open " + what +
         ": install the udev rules (sudo cp assets/udev/70-icocal.rules /etc/udev/rules.d/ && "
         "sudo udevadm control --reload && sudo udevadm trigger), then unplug and replug the "
         "device; see docs/devices.md, \"Permissions\"";
}

}  // namespace detail

}  // namespace icocal
