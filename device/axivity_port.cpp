// The AX3/AX6 CDC serial protocol (commands and answers), and finding the devices in sysfs
// and the mount table.
#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/files/axivity_key.hpp"
#include "device/axivity.hpp"
#include "device/factories.hpp"

namespace icocal::axivity {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::vector<std::string_view> splitComma(std::string_view text) {
  std::vector<std::string_view> parts;
  while (true) {
    const std::size_t at = text.find(',');
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) break;
    text.remove_prefix(at + 1);
  }
  return parts;
}

bool toInt(std::string_view s, int& out) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && ec == std::errc{} && end == s.data() + s.size();
}

bool toDouble(std::string_view s, double& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && ec == std::errc{} && end == s.data() + s.size();
}

// The value after "KEY=" of an answer.
Result<std::string_view> valueOf(std::string_view answer, std::string_view key) {
  if (answer.substr(0, key.size()) != key) {
    return Error{"expected an answer starting '" + std::string(key) + "', got '" +
                 std::string(answer) + "'"};
  }
  return answer.substr(key.size());
}

std::string readText(const fs::path& path) {
  std::ifstream in(path);
  std::string text;
  std::getline(in, text);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
    text.pop_back();
  return text;
}

// Mount table fields are escaped as octal (\040 for a space).
std::string unescapeMount(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 3 < s.size()) {
      const std::string_view oct = s.substr(i + 1, 3);
      if (oct.size() == 3 &&
          std::all_of(oct.begin(), oct.end(), [](char c) { return c >= '0' && c <= '7'; })) {
        out += static_cast<char>((oct[0] - '0') * 64 + (oct[1] - '0') * 8 + (oct[2] - '0'));
        i += 3;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

// Names of the processes that have the character device `path` open (from /proc/*/fd).
std::string holdersOf(const std::string& path) {
  struct stat target {};
  if (::stat(path.c_str(), &target) != 0) return {};
  std::string names;
  std::error_code ec;
  for (const auto& proc : fs::directory_iterator("/proc", ec)) {
    const std::string pid = proc.path().filename().string();
    if (pid.empty() || !std::all_of(pid.begin(), pid.end(), ::isdigit)) continue;
    std::error_code fd_ec;
    for (const auto& fd : fs::directory_iterator(proc.path() / "fd", fd_ec)) {
      struct stat st {};
      if (::stat(fd.path().c_str(), &st) == 0 && st.st_rdev == target.st_rdev &&
          S_ISCHR(st.st_mode)) {
        const std::string comm = readText(proc.path() / "comm");
        if (!names.empty()) names += ", ";
        names += (comm.empty() ? "?" : comm) + " (pid " + pid + ")";
        break;
      }
    }
  }
  return names;
}

Error heldError(const std::string& path) {
  const std::string who = holdersOf(path);
  return Error{"the Axivity serial port '" + path + "' is held by another program" +
               (who.empty() ? std::string() : ": " + who) +
               ". Close it (OmGui, a serial terminal, ModemManager), then try again"};
}

}  // namespace

double rateFrequencyHz(int code) {
  return 3200.0 / static_cast<double>(1 << (15 - (code & 15)));
}
int rateRangeG(int code) {
  return 16 >> ((code >> 6) & 3);
}

Result<Identity> parseIdentity(std::string_view answer) {
  auto value = valueOf(answer, "ID=");
  if (!value) return value.error();
  const auto parts = splitComma(*value);
  if (parts.size() < 4 || parts[0].empty()) {
    return Error{"the ID answer '" + std::string(answer) +
                 "' is not ID=<type>,<hardware>,<firmware>,<device id>"};
  }
  Identity id;
  id.type = std::string(parts[0]);
  id.hardware = std::string(parts[1]);
  id.firmware = std::string(parts[2]);
  id.device_id = std::string(parts[3]);
  return id;
}

Result<RateSetting> parseRate(std::string_view answer) {
  auto value = valueOf(answer, "RATE=");
  if (!value) return value.error();
  const auto parts = splitComma(*value);
  RateSetting r;
  if (parts.size() < 2 || !toInt(parts[0], r.code) || !toDouble(parts[1], r.frequency_hz) ||
      r.code < 0 || r.code > 255) {
    return Error{"the RATE answer '" + std::string(answer) + "' is not RATE=<code>,<hz>"};
  }
  int gyro = 0;
  if (parts.size() >= 3 && toInt(parts[2], gyro)) r.gyro_range_dps = gyro;
  return r;
}

Result<Battery> parseBattery(std::string_view answer) {
  auto value = valueOf(answer, "$BATT=");
  if (!value) return value.error();
  const auto parts = splitComma(*value);
  Battery b;
  int charged = 0;
  if (parts.size() < 5 || !toInt(parts[0], b.raw) || !toInt(parts[1], b.millivolts) ||
      !toInt(parts[3], b.percent) || !toInt(parts[4], charged)) {
    return Error{"the battery answer '" + std::string(answer) +
                 "' is not $BATT=<raw>,<mV>,mV,<percent>,<charged>"};
  }
  b.charged = charged != 0;
  return b;
}

Result<Temperature> parseTemperature(std::string_view answer) {
  auto value = valueOf(answer, "$TEMP=");
  if (!value) return value.error();
  const auto parts = splitComma(*value);
  Temperature t;
  int tenths = 0;
  if (parts.size() < 3 || !toInt(parts[0], t.raw) || !toInt(parts[1], tenths) ||
      parts[2] != "0.1dC" || tenths < -600 || tenths > 1200) {
    return Error{"the temperature answer '" + std::string(answer) +
                 "' is not $TEMP=<raw>,<tenths of °C>,0.1dC"};
  }
  t.celsius = tenths / 10.0;
  return t;
}

bool parsePreviewLine(std::string_view line, std::array<int, 6>& values, int& count) {
  if (line.empty() || line.find('=') != std::string_view::npos) return false;
  const auto parts = splitComma(line);
  if (parts.size() != 3 && parts.size() != 6) return false;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!toInt(parts[i], values[i])) return false;
  }
  count = static_cast<int>(parts.size());
  return true;
}

// ---------------------------------------------------------------------------------------------

Port::~Port() {
  close();
}
Port::Port(Port&& other) noexcept {
  *this = std::move(other);
}
Port& Port::operator=(Port&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    buffer_ = std::move(other.buffer_);
    hung_up_ = other.hung_up_;
  }
  return *this;
}

void Port::close() {
  if (fd_ >= 0) {
    ::ioctl(fd_, TIOCNXCL);
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }
  fd_ = -1;
  buffer_.clear();
}

Result<Port> Port::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == EBUSY) return heldError(path);
    if (err == EACCES || err == EPERM) {
      return Error{detail::permissionAdvice("the Axivity serial port '" + path + "'") +
                   " (or add yourself to the dialout group)"};
    }
    if (err == ENOENT) {
      return Error{"the Axivity serial port '" + path +
                   "' does not exist: is the device plugged in? `icocal devices` lists it"};
    }
    return Error{"cannot open the Axivity serial port '" + path + "': " + std::strerror(err)};
  }
  termios tio{};
  if (!::isatty(fd) || ::tcgetattr(fd, &tio) != 0) {
    ::close(fd);
    return Error{"'" + path + "' is not a serial port (not a terminal device)"};
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return heldError(path);
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  ::cfsetispeed(&tio, B115200);
  ::cfsetospeed(&tio, B115200);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return Error{"cannot configure '" + path + "' as a raw serial port: " + std::strerror(err)};
  }
  ::ioctl(fd, TIOCEXCL);  // no other program opens it while icocal has it (root excepted)
  Port port;
  port.fd_ = fd;
  port.path_ = path;
  return port;
}

Status Port::send(std::string_view command) {
  if (fd_ < 0) return Error{"the Axivity serial port is not open"};
  std::string line = "\r\n";
  line += command;
  line += "\r\n";
  std::size_t done = 0;
  const auto deadline = Clock::now() + std::chrono::milliseconds(1000);
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
      hung_up_ = true;
      return Error{"cannot write to '" + path_ + "': " + std::strerror(errno)};
    } else if (Clock::now() > deadline) {
      return Error{"the device on '" + path_ + "' does not take commands (write timed out)"};
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return Ok{};
}

std::optional<std::string> Port::readLine(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    const std::size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.pop_back();
      while (!line.empty() && line.front() == '\r') line.erase(0, 1);
      return line;
    }
    if (buffer_.size() > 4096) buffer_.clear();  // no line is that long: noise
    if (fd_ < 0) return std::nullopt;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left < 0) return std::nullopt;
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left));
    if (ready < 0) {
      if (errno == EINTR) continue;
      hung_up_ = true;
      return std::nullopt;
    }
    if (ready == 0) return std::nullopt;
    if ((p.revents & POLLIN) == 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
      hung_up_ = true;
      return std::nullopt;
    }
    char chunk[1024];
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) {
      hung_up_ = true;
      return std::nullopt;
    }
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

void Port::drain(std::chrono::milliseconds quiet) {
  while (readLine(quiet)) {
  }
  buffer_.clear();
}

Result<std::string> Port::ask(std::string_view command, std::string_view prefix,
                              std::chrono::milliseconds timeout) {
  Status sent = send(command);
  if (!sent) return sent.error();
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    auto line = readLine(left);
    if (!line) {
      if (hung_up_) return Error{"the device on '" + path_ + "' went away (unplugged?)"};
      break;
    }
    if (line->rfind(prefix, 0) == 0) return *line;
    if (line->rfind("ERROR", 0) == 0) {
      return Error{"the device on '" + path_ + "' answered '" + *line + "' to '" +
                   std::string(command) + "'"};
    }
  }
  return Error{"the device on '" + path_ + "' did not answer '" + std::string(command) +
               "' within " + std::to_string(timeout.count()) +
               " ms: is it an Axivity AX3/AX6 out of its bootloader? Wait a few seconds after "
               "plugging it in, or unplug and replug it"};
}

Result<Identity> Port::identity() {
  auto answer = ask("ID", "ID=");
  if (!answer) return answer.error();
  return parseIdentity(*answer);
}

Result<RateSetting> Port::rate() {
  auto answer = ask("RATE", "RATE=");
  if (!answer) return answer.error();
  return parseRate(*answer);
}

Status Port::setRate(int code) {
  auto answer = ask("RATE " + std::to_string(code), "RATE=");
  if (!answer) return answer.error();
  auto r = parseRate(*answer);
  if (!r) return r.error();
  if (r->code != code) {
    return Error{"the device on '" + path_ + "' was asked for rate code " + std::to_string(code) +
                 " and answered " + *answer};
  }
  return Ok{};
}

Result<std::string> Port::clock() {
  auto answer = ask("TIME", "TIME=");
  if (!answer) return answer.error();
  return answer->substr(5);
}

Result<Battery> Port::battery() {
  auto answer = ask("SAMPLE 1", "$BATT=");
  if (!answer) return answer.error();
  return parseBattery(*answer);
}

Result<Temperature> Port::temperature() {
  auto answer = ask("SAMPLE 3", "$TEMP=");
  if (!answer) return answer.error();
  return parseTemperature(*answer);
}

Result<std::string> Port::readMetadata() {
  std::string metadata;
  for (int chunk = 0; chunk < 14; ++chunk) {
    char key[16];
    std::snprintf(key, sizeof key, "ANNOTATE%02d", chunk);
    auto answer = ask(key, std::string(key) + "=");
    if (!answer) return answer.error();
    std::string text = answer->substr(11);
    text.resize(32, ' ');
    metadata += text;
  }
  return metadata;
}

Status Port::writeMetadata(std::string_view metadata) {
  if (metadata.size() > 448) return Error{"metadata longer than 448 characters"};
  std::string padded(metadata);
  padded.resize(448, ' ');
  for (int chunk = 0; chunk < 14; ++chunk) {
    char key[16];
    std::snprintf(key, sizeof key, "ANNOTATE%02d", chunk);
    std::string text = padded.substr(static_cast<std::size_t>(chunk) * 32, 32);
    for (char& c : text) {
      if (static_cast<unsigned char>(c) < 32) c = '|';
    }
    auto answer = ask(std::string(key) + "=" + text, std::string(key) + "=");
    if (!answer) return answer.error();
    std::string stored = answer->substr(11);
    stored.resize(32, ' ');
    if (stored != text) {
      return Error{"the device stored chunk " + std::to_string(chunk) + " of its metadata as '" +
                   stored + "' instead of '" + text + "'"};
    }
  }
  return Ok{};
}

// ---------------------------------------------------------------------------------------------

namespace {

// A .cwa time stamp: (MSB) YYYYYYMM MMDDDDDh hhhhmmmm mmssssss (LSB), year from 2000.
bool unpackCwaTime(std::uint32_t v, std::string& text, std::int64_t& seconds) {
  const int year = static_cast<int>(v >> 26) + 2000, month = static_cast<int>((v >> 22) & 15),
            day = static_cast<int>((v >> 17) & 31), hour = static_cast<int>((v >> 12) & 31),
            minute = static_cast<int>((v >> 6) & 63), second = static_cast<int>(v & 63);
  if (v == 0 || month < 1 || month > 12 || day < 1 || hour > 23 || minute > 59 || second > 59)
    return false;
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02d %02d:%02d:%02d", year, month, day, hour,
                minute, second);
  text = buffer;
  // Days from civil (proleptic Gregorian), for the length only.
  const int y = year - (month <= 2);
  const int era = y / 400;
  const int yoe = y - era * 400;
  const int doy = (153 * (month + (month > 2 ? -3 : 9)) + 2) / 5 + day - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  seconds =
      (static_cast<std::int64_t>(era) * 146097 + doe) * 86400 + hour * 3600 + minute * 60 + second;
  return true;
}

std::uint32_t le32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

}  // namespace

bool describeCwaFile(const std::string& path, FoundDevice& into) {
  std::ifstream in(path, std::ios::binary);
  unsigned char header[1024];
  if (!in.read(reinterpret_cast<char*>(header), sizeof header)) return false;
  if (header[0] != 'M' || header[1] != 'D') return false;
  const std::string annotation(reinterpret_cast<const char*>(header + 64), 448);
  for (const auto& [key, value] : parseUrlMetadata(annotation)) {
    if (key == kIcocalMetadataKey) into.recording_has_icocal_key = true;
  }
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec || size < 1024 + 512) return true;
  const std::uint64_t blocks = (size - 1024) / 512;
  unsigned char block[512];
  std::int64_t first_s = 0, last_s = 0;
  in.seekg(1024);
  if (!in.read(reinterpret_cast<char*>(block), sizeof block) || block[0] != 'A' || block[1] != 'X')
    return true;
  if (!unpackCwaTime(le32(block + 14), into.recording_start, first_s)) return true;
  in.seekg(static_cast<std::streamoff>(1024 + (blocks - 1) * 512));
  if (!in.read(reinterpret_cast<char*>(block), sizeof block) || block[0] != 'A' || block[1] != 'X')
    return true;
  if (unpackCwaTime(le32(block + 14), into.recording_end, last_s))
    into.recording_s = static_cast<double>(last_s - first_s);
  return true;
}

std::string mountTablePath() {
  const char* path = std::getenv("ICOCAL_MOUNT_TABLE");
  return path && *path ? std::string(path) : std::string("/proc/self/mounts");
}

std::vector<FoundDevice> findDevices(const std::string& sysfs_root, const std::string& mounts) {
  std::vector<FoundDevice> found;
  std::error_code ec;
  const fs::path devices = fs::path(sysfs_root) / "bus/usb/devices";
  // The mount table, device → mount point.
  std::vector<std::pair<std::string, std::string>> table;
  {
    std::ifstream in(mounts.empty() ? mountTablePath() : mounts);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string dev, dir;
      if (fields >> dev >> dir) table.emplace_back(unescapeMount(dev), unescapeMount(dir));
    }
  }
  for (const auto& entry : fs::directory_iterator(devices, ec)) {
    const fs::path dir = entry.path();
    const std::string vid = readText(dir / "idVendor"), pid = readText(dir / "idProduct");
    if (vid.empty()) continue;
    unsigned v = 0, p = 0;
    std::from_chars(vid.data(), vid.data() + vid.size(), v, 16);
    std::from_chars(pid.data(), pid.data() + pid.size(), p, 16);
    if (v != kVid || p != kPid) continue;
    FoundDevice d;
    d.serial = readText(dir / "serial");
    d.sysfs_path = dir.string();
    // Interfaces are subdirectories "<name>:<config>.<interface>": the CDC one has tty/<name>,
    // the mass storage one has host*/target*/…/block/<disk>[/<partition>].
    const std::string name = dir.filename().string();
    std::vector<std::string> disks;
    std::error_code ec2;
    for (const auto& iface : fs::directory_iterator(dir, ec2)) {
      const std::string iname = iface.path().filename().string();
      if (iname.rfind(name + ":", 0) != 0) continue;
      std::error_code ec3;
      for (const auto& tty : fs::directory_iterator(iface.path() / "tty", ec3)) {
        d.tty = "/dev/" + tty.path().filename().string();
      }
      std::error_code ec4;
      for (auto it = fs::recursive_directory_iterator(iface.path(), ec4);
           it != fs::recursive_directory_iterator(); it.increment(ec4)) {
        if (ec4) break;
        if (it.depth() > 8) {
          it.disable_recursion_pending();
          continue;
        }
        if (it->path().filename() != "block") continue;
        it.disable_recursion_pending();
        std::error_code ec5;
        for (const auto& disk : fs::directory_iterator(it->path(), ec5)) {
          bool partitions = false;
          std::error_code ec6;
          for (const auto& part : fs::directory_iterator(disk.path(), ec6)) {
            if (fs::exists(part.path() / "partition")) {
              disks.push_back(part.path().filename().string());
              partitions = true;
            }
          }
          if (!partitions) disks.push_back(disk.path().filename().string());
        }
      }
    }
    for (const std::string& disk : disks) {
      if (d.block.empty()) d.block = "/dev/" + disk;
      for (const auto& [dev, mount_point] : table) {
        if (dev == "/dev/" + disk) {
          d.block = dev;
          d.mount_point = mount_point;
        }
      }
      if (!d.mount_point.empty()) break;
    }
    if (!d.mount_point.empty()) {
      for (const char* file : {"CWA-DATA.CWA", "cwa-data.cwa"}) {
        const fs::path data = fs::path(d.mount_point) / file;
        std::error_code ec7;
        if (fs::is_regular_file(data, ec7)) {
          d.data_file = data.string();
          d.data_size = fs::file_size(data, ec7);
          describeCwaFile(d.data_file, d);
          break;
        }
      }
    }
    found.push_back(std::move(d));
  }
  std::sort(found.begin(), found.end(),
            [](const FoundDevice& a, const FoundDevice& b) { return a.serial < b.serial; });
  return found;
}

Result<std::string> resolvePort(std::string_view spec) {
  if (!spec.empty() && spec.front() == '/') {
    std::error_code ec;
    if (!fs::exists(std::string(spec), ec)) {
      return Error{"the serial port '" + std::string(spec) +
                   "' does not exist: is the Axivity device plugged in? `icocal devices` lists it"};
    }
    return std::string(spec);
  }
  const std::vector<FoundDevice> devices = findDevices();
  std::vector<const FoundDevice*> matches;
  std::string all;
  for (const FoundDevice& d : devices) {
    if (!all.empty()) all += ", ";
    all += d.serial;
    std::string a = d.serial, b(spec);
    std::transform(a.begin(), a.end(), a.begin(), ::toupper);
    std::transform(b.begin(), b.end(), b.begin(), ::toupper);
    if (spec.empty() || a == b) matches.push_back(&d);
  }
  if (devices.empty()) {
    return Error{
        "no Axivity AX3/AX6 is connected (USB 04d8:0057 not found in sysfs): plug it "
        "in and wait a few seconds for its bootloader to hand over; `icocal devices` "
        "lists what is connected"};
  }
  if (matches.empty()) {
    return Error{"no Axivity device with serial '" + std::string(spec) + "' is connected (found " +
                 all + "); give one of those, e.g. axivity:" + devices.front().serial};
  }
  if (matches.size() > 1) {
    return Error{"several Axivity devices are connected (" + all +
                 "): say which, e.g. axivity:" + devices.front().serial};
  }
  if (matches.front()->tty.empty()) {
    return Error{"the Axivity device " + matches.front()->serial +
                 " has no serial port: the cdc_acm driver is not bound to it (is the module "
                 "loaded? `lsmod | grep cdc_acm`)"};
  }
  return matches.front()->tty;
}

Result<SendReport> sendCalibration(std::string_view spec, const Calibration& calibration,
                                   std::string_view date) {
  auto path = resolvePort(spec);
  if (!path) return path.error();
  auto port = Port::open(*path);
  if (!port) return port.error();
  (void)port->send("");  // ends a preview stream, if one was left running
  port->drain(std::chrono::milliseconds(40));
  SendReport report;
  report.port = *path;
  auto id = port->identity();
  if (!id) return id.error();
  if (id->type != "CWA" && id->type != "AX6") {
    return Error{"the device on '" + *path + "' answered ID=" + id->type +
                 ",…: it is not an Axivity AX3 or AX6; nothing was written"};
  }
  report.identity = *id;
  auto metadata = port->readMetadata();
  if (!metadata) return metadata.error();
  report.before = std::string(trimAxivityMetadata(*metadata));
  report.value = encodeIcocalKeyValue(calibration, date);
  auto updated = withIcocalKey(report.before, report.value);
  if (!updated) return updated.error();
  Status written = port->writeMetadata(*updated);
  if (!written) {
    return Error{"writing the metadata failed part way (" + written.error().message +
                 "): the device may hold a mix of old and new chunks. The old metadata was: " +
                 report.before};
  }
  auto back = port->readMetadata();
  if (!back)
    return Error{"the metadata was written but could not be read back: " + back.error().message};
  std::string expected = *updated;
  expected.resize(kAxivityMetadataSize, ' ');
  if (*back != expected) {
    return Error{"the metadata read back differs from what was written: the device now holds '" +
                 std::string(trimAxivityMetadata(*back)) + "'; the old metadata was '" +
                 report.before + "'"};
  }
  auto decoded = findIcocalKey(parseUrlMetadata(*back));
  if (!decoded) return Error{"the key read back does not decode: " + decoded.error().message};
  report.after = std::string(trimAxivityMetadata(*back));
  return report;
}

}  // namespace icocal::axivity

namespace icocal::detail {

void enumerateAxivity(std::vector<SourceEntry>& out) {
  for (const axivity::FoundDevice& d : axivity::findDevices()) {
    SourceEntry e;
    e.spec = "axivity:" + d.serial;
    e.info.transport = Transport::Serial;
    e.info.vid = axivity::kVid;
    e.info.pid = axivity::kPid;
    e.info.serial = d.serial;
    e.info.path = d.tty;
    const bool ax6 = d.serial.rfind("AX6", 0) == 0;
    e.info.name = std::string("Axivity ") + (ax6 ? "AX6 " : "AX3 ") + d.serial;
    e.info.profile = ax6 ? "axivity-ax6" : "axivity-ax3";
    e.matched = true;
    std::string note;
    if (d.tty.empty()) {
      note = "no serial port bound (cdc_acm)";
    } else if (auto port = axivity::Port::open(d.tty); !port) {
      note = port.error().message;
    } else {
      (void)port->send("");
      port->drain(std::chrono::milliseconds(20));
      auto id = port->identity();
      auto battery = port->battery();
      auto clock = port->clock();
      auto rate = port->rate();
      char text[256];
      if (id)
        note += "ID " + id->type + "," + id->hardware + "," + id->firmware + "," + id->device_id;
      if (battery) {
        std::snprintf(text, sizeof text, "; battery %d %% (%d mV)%s", battery->percent,
                      battery->millivolts, battery->charged ? ", charged" : "");
        note += text;
      }
      if (clock) note += "; clock " + *clock;
      if (rate) {
        std::snprintf(text, sizeof text, "; rate code %d (%g Hz, ±%d g)", rate->code,
                      axivity::rateFrequencyHz(rate->code), axivity::rateRangeG(rate->code));
        note += text;
      }
      if (!id) note += id.error().message;
    }
    if (!d.data_file.empty()) {
      char text[256];
      std::snprintf(text, sizeof text, "; recording %s: %.1f MB", d.data_file.c_str(),
                    static_cast<double>(d.data_size) / 1e6);
      note += text;
      if (!d.recording_start.empty()) {
        std::snprintf(text, sizeof text, ", from %s, %.1f h", d.recording_start.c_str(),
                      d.recording_s / 3600.0);
        note += text;
      }
      if (d.recording_has_icocal_key) note += ", carries an _icocal calibration";
    } else if (!d.block.empty()) {
      note += "; drive " + d.block + " not mounted";
    }
    e.note = note;
    out.push_back(std::move(e));
  }
}

}  // namespace icocal::detail
