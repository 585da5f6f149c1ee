// The `serial:PORT[:BAUD]` source: libserialport opens and configures the port (8N1, no flow
// control); the reader thread polls its descriptor, splits lines and parses them. A hang-up
// (POLLHUP, EIO, end of file) sets Disconnected and the port is reopened when it returns.
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include <libserialport.h>

#include "core/capture/saturation.hpp"
#include "device/factories.hpp"
#include "device/line_parser.hpp"
#include "device/profile.hpp"

namespace icocal::detail {
namespace {

using Clock = std::chrono::steady_clock;

std::string lastSerialError() {
  char* message = sp_last_error_message();
  std::string text = message ? message : "unknown error";
  sp_free_error_message(message);
  return text;
}

class SerialSource final : public ImuSource {
 public:
  SerialSource(std::string port, int baud, const SourceOptions& options)
      : ImuSource(options), port_name_(std::move(port)), baud_(baud) {
    info_.transport = Transport::Serial;
    info_.path = port_name_;
    info_.name = "serial device on " + port_name_;
    info_.units = "as sent";
    info_.input.sensitivity = 1.0;
  }
  ~SerialSource() override {
    stop();
    closePort();
  }

  Status open() override {
    Status opened = openPort();
    if (!opened) {
      setStatus(ConnectionStatus::Closed, opened.error().message);
      return opened;
    }
    // Profile: the one asked for, else one matching the port's USB ids, else a wildcard.
    auto profile = resolveProfile(options_, Transport::Serial, info_.vid, info_.pid);
    if (profile) {
      profile_ = std::move(profile).value();
      profile_->describe(info_);
      format_ = profile_->line_format;
      time_scale_ = profile_->time_scale;
    } else if (!options_.profile.empty()) {
      closePort();
      setStatus(ConnectionStatus::Closed, profile.error().message);
      return profile.error();
    }
    setStatus(ConnectionStatus::Open);
    return Ok{};
  }

 protected:
  Status beginStreaming() override {
    started_ = Clock::now();
    return sendCommands(true);
  }
  void endStreaming() override {
    if (isOpen()) (void)sendCommands(false);
  }

  void readerLoop(std::stop_token stop) override {
    char buffer[4096];
    std::string_view line;
    while (!stop.stop_requested()) {
      if (!isOpen()) {
        reconnect(stop);
        continue;
      }
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, 50);
      if (ready < 0) {
        if (errno == EINTR) continue;
        hangUp(std::string("poll failed: ") + std::strerror(errno));
        continue;
      }
      if (ready == 0) continue;
      if ((p.revents & POLLIN) == 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
        hangUp("the port hung up");
        continue;
      }
      const ssize_t n = ::read(fd_, buffer, sizeof buffer);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) {
        hangUp(n == 0 ? "end of data (hang-up)"
                      : std::string("read failed: ") + std::strerror(errno));
        continue;
      }
      const double t_host = std::chrono::duration<double>(Clock::now() - started_).count();
      splitter_.feed(std::string_view(buffer, static_cast<std::size_t>(n)));
      bool overlong = false;
      while (splitter_.next(line, overlong)) {
        if (overlong) {
          countMalformed();
          continue;
        }
        LineOutcome o = parseLine(line, format_, time_scale_);
        if (o.kind == LineKind::Malformed) {
          countMalformed();
          if (format_ == LineFormat::Raw && !warned_plain_lines_ &&
              parseLine(line, LineFormat::Auto).kind == LineKind::Sample) {
            // Plain numbers say nothing of their units: reading them as 1/8192 g would make
            // every motion look still. Refuse them, and say how to read them.
            warned_plain_lines_ = true;
            setStatus(status(), "the device sends plain x,y,z lines, but profile '" +
                                    info_.profile +
                                    "' reads only MotionCal Raw: lines: give a profile with "
                                    "the lines' units (--profile FILE, docs/device-protocol.md)");
          }
        } else if (o.kind == LineKind::Sample) {
          if (!o.has_time) o.sample.t = t_host;
          if (readingSaturated(o.sample, info_.input)) o.sample.flags |= kSampleSaturated;
          publish(o.sample);
        }
      }
    }
  }

 private:
  Status openPort() {
    sp_port* port = nullptr;
    if (sp_get_port_by_name(port_name_.c_str(), &port) != SP_OK) {
      // libserialport describes ports through sysfs; a pseudo-terminal (or another tty it
      // cannot describe) is opened directly as a POSIX terminal instead.
      const std::string why = lastSerialError();
      if (::access(port_name_.c_str(), F_OK) != 0) {
        return Error{"serial port '" + port_name_ + "' not found (" + why +
                     "): is the device plugged in? `icocal devices` lists the ports"};
      }
      return openPosixTty();
    }
    if (sp_open(port, SP_MODE_READ_WRITE) != SP_OK) {
      const int err = errno;
      const std::string why = lastSerialError();
      sp_free_port(port);
      if (err == EACCES || err == EPERM) return permissionError();
      return Error{"cannot open serial port '" + port_name_ + "': " + why};
    }
    if (sp_set_baudrate(port, baud_) != SP_OK || sp_set_bits(port, 8) != SP_OK ||
        sp_set_parity(port, SP_PARITY_NONE) != SP_OK || sp_set_stopbits(port, 1) != SP_OK ||
        sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE) != SP_OK) {
      const std::string why = lastSerialError();
      sp_close(port);
      sp_free_port(port);
      return Error{"cannot configure serial port '" + port_name_ + "' for " +
                   std::to_string(baud_) + " baud 8N1: " + why};
    }
    int fd = -1;
    sp_get_port_handle(port, &fd);
    port_ = port;
    fd_ = fd;
    if (sp_get_port_transport(port) == SP_TRANSPORT_USB && status() == ConnectionStatus::Closed) {
      int vid = 0, pid = 0;
      if (sp_get_port_usb_vid_pid(port, &vid, &pid) == SP_OK) {
        info_.vid = static_cast<std::uint16_t>(vid);
        info_.pid = static_cast<std::uint16_t>(pid);
      }
      if (const char* serial = sp_get_port_usb_serial(port)) info_.serial = serial;
      if (const char* product = sp_get_port_usb_product(port)) {
        info_.name = std::string(product) + " on " + port_name_;
      }
    }
    return Ok{};
  }

  Error permissionError() const {
    return Error{permissionAdvice("serial port '" + port_name_ + "'") +
                 " (or add yourself to the dialout group)"};
  }

  static speed_t baudConstant(int baud) {
    switch (baud) {
      case 9600:
        return B9600;
      case 19200:
        return B19200;
      case 38400:
        return B38400;
      case 57600:
        return B57600;
      case 115200:
        return B115200;
      case 230400:
        return B230400;
      case 460800:
        return B460800;
      case 921600:
        return B921600;
      case 1000000:
        return B1000000;
      case 2000000:
        return B2000000;
      default:
        return B0;
    }
  }

  Status openPosixTty() {
    const int fd = ::open(port_name_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      if (errno == EACCES || errno == EPERM) return permissionError();
      return Error{"cannot open serial port '" + port_name_ + "': " + std::strerror(errno)};
    }
    termios tio{};
    if (!::isatty(fd) || ::tcgetattr(fd, &tio) != 0) {
      ::close(fd);
      return Error{"'" + port_name_ + "' is not a serial port (not a terminal device)"};
    }
    const speed_t speed = baudConstant(baud_);
    if (speed == B0) {
      ::close(fd);
      return Error{"baud rate " + std::to_string(baud_) + " is not supported on '" + port_name_ +
                   "'; use 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600"};
    }
    ::cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    ::cfsetispeed(&tio, speed);
    ::cfsetospeed(&tio, speed);
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
      const int err = errno;
      ::close(fd);
      return Error{"cannot configure '" + port_name_ + "' for " + std::to_string(baud_) +
                   " baud 8N1: " + std::strerror(err)};
    }
    posix_fd_ = fd;
    fd_ = fd;
    return Ok{};
  }

  bool isOpen() const { return fd_ >= 0; }

  void closePort() {
    if (port_) {
      sp_close(port_);
      sp_free_port(port_);
      port_ = nullptr;
    }
    if (posix_fd_ >= 0) ::close(posix_fd_);
    posix_fd_ = -1;
    fd_ = -1;
  }

  Status sendCommands(bool start) {
    if (!profile_) return Ok{};
    for (const DeviceCommand& c : start ? profile_->start : profile_->stop) {
      if (c.kind != DeviceCommand::Kind::SerialText) continue;
      const int n = sp_blocking_write(port_, c.bytes.data(), c.bytes.size(), 500);
      if (n < 0 || static_cast<std::size_t>(n) != c.bytes.size()) {
        return Error{"cannot send the " + std::string(start ? "start" : "stop") + " command to '" +
                     port_name_ + "': " + lastSerialError()};
      }
      if (c.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(c.delay_ms));
    }
    return Ok{};
  }

  bool writeAll(const std::vector<std::uint8_t>& bytes) const {
    std::size_t done = 0;
    const auto deadline = Clock::now() + std::chrono::milliseconds(500);
    while (done < bytes.size() && Clock::now() < deadline) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
        return false;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    return done == bytes.size();
  }

  void hangUp(const std::string& why) {
    closePort();
    splitter_.clear();  // the rest of a partial line never comes
    warned_plain_lines_ = false;
    setStatus(ConnectionStatus::Disconnected,
              "serial port '" + port_name_ + "': " + why + "; waiting for it to come back");
  }

  void reconnect(const std::stop_token& stop) {
    if (!waitForRescan(stop)) return;
    if (openPort() && sendCommands(true)) {
      countReconnect();
      setStatus(ConnectionStatus::Streaming);
    } else {
      closePort();
    }
  }

  std::string port_name_;
  int baud_;
  sp_port* port_ = nullptr;  // when libserialport opened it
  int posix_fd_ = -1;        // when opened as a plain terminal
  int fd_ = -1;
  std::optional<DeviceProfile> profile_;
  LineFormat format_ = LineFormat::Auto;
  double time_scale_ = 1.0;
  LineSplitter splitter_;
  bool warned_plain_lines_ = false;  // reader thread only
  Clock::time_point started_ = Clock::now();
};

}  // namespace

std::unique_ptr<ImuSource> makeSerialSource(const std::string& port, int baud,
                                            const SourceOptions& options) {
  return std::make_unique<SerialSource>(port, baud, options);
}

void enumerateSerial(const ProfileSet& profiles, std::vector<SourceEntry>& out) {
  sp_port** ports = nullptr;
  if (sp_list_ports(&ports) != SP_OK || !ports) return;
  for (sp_port** p = ports; *p; ++p) {
    SourceEntry e;
    const char* name = sp_get_port_name(*p);
    e.spec = std::string("serial:") + name;
    e.info.transport = Transport::Serial;
    e.info.path = name;
    const char* description = sp_get_port_description(*p);
    e.info.name = description ? description : name;
    if (sp_get_port_transport(*p) == SP_TRANSPORT_USB) {
      int vid = 0, pid = 0;
      if (sp_get_port_usb_vid_pid(*p, &vid, &pid) == SP_OK) {
        e.info.vid = static_cast<std::uint16_t>(vid);
        e.info.pid = static_cast<std::uint16_t>(pid);
      }
      if (const char* serial = sp_get_port_usb_serial(*p)) e.info.serial = serial;
    }
    if (const DeviceProfile* profile = profiles.find(Transport::Serial, e.info.vid, e.info.pid)) {
      e.matched = profile->vid != 0;  // a wildcard profile is a guess, not a match
      e.info.profile = profile->name;
      e.info.rate_hz = profile->rate_hz;
      e.info.input = profile->inputUnits();
      e.note = e.matched ? "profile " + profile->name
                         : "unknown serial device; lines parsed as " + profile->name;
    }
    if (::access(name, R_OK | W_OK) != 0 && errno == EACCES) {
      e.note = "no permission: install assets/udev/70-icocal.rules or join the dialout group";
    }
    out.push_back(std::move(e));
  }
  sp_free_port_list(ports);
}

}  // namespace icocal::detail
