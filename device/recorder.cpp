// CSV recording of samples with a self-describing header.
#include "device/recorder.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <istream>
#include <sstream>

#include "core/model/number_text.hpp"

namespace icocal {

void CsvRecorder::FileCloser::operator()(std::FILE* f) const {
  if (f) std::fclose(f);
}

CsvRecorder::~CsvRecorder() = default;

namespace {

// One value: whole numbers without a fraction, others with enough digits to round-trip counts.
// std::to_chars, not printf: the file must not depend on the locale (a decimal comma).
void appendNumber(std::string& line, double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15) {
    appendFixed(line, v, 0);
  } else {
    appendGeneral(line, v, 9);
  }
}

}  // namespace

Result<CsvRecorder> CsvRecorder::create(const std::string& path, const DeviceInfo& device,
                                        bool with_temperature) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    return Error{"cannot create recording '" + path + "': " + std::strerror(errno) +
                 "; choose a writable location"};
  }
  CsvRecorder r;
  r.file_.reset(f);
  r.path_ = path;
  r.with_temperature_ = with_temperature;
  char vidpid[16];
  std::snprintf(vidpid, sizeof vidpid, "%04x:%04x", device.vid, device.pid);
  std::fprintf(f, "# icocal recording\n");
  std::fprintf(f, "# device: %s\n", device.name.c_str());
  std::fprintf(f, "# transport: %s\n", transportName(device.transport));
  std::fprintf(f, "# vid_pid: %s\n", vidpid);
  if (!device.serial.empty()) std::fprintf(f, "# serial: %s\n", device.serial.c_str());
  if (!device.profile.empty()) std::fprintf(f, "# profile: %s\n", device.profile.c_str());
  std::fprintf(f, "# units: %s (t in s, temp in degC)\n", device.units.c_str());
  std::fprintf(f, "# sensitivity_per_g: %s\n", generalText(device.input.sensitivity, 9).c_str());
  std::fprintf(f, "# zero: %s,%s,%s\n", generalText(device.input.zero.x(), 9).c_str(),
               generalText(device.input.zero.y(), 9).c_str(),
               generalText(device.input.zero.z(), 9).c_str());
  std::fprintf(f, "# range_g: %s\n", generalText(device.input.range_g, 9).c_str());
  std::fprintf(f, "# rate_hz: %s\n", generalText(device.rate_hz, 9).c_str());
  if (std::isfinite(device.pose_error_g))  // the profile's, for `icocal calibrate`'s verdict
    std::fprintf(f, "# pose_error_mg: %s\n", generalText(device.pose_error_g * 1000.0, 6).c_str());
  std::fprintf(f, with_temperature ? "t,x,y,z,temp,flags\n" : "t,x,y,z,flags\n");
  if (std::ferror(f))
    return Error{"cannot write recording '" + path + "': " + std::strerror(errno)};
  return r;
}

Status CsvRecorder::write(std::span<const Sample> samples) {
  if (!file_) return Error{"recording '" + path_ + "' is closed"};
  std::string line;
  line.reserve(96);
  for (const Sample& s : samples) {
    line.clear();
    appendFixed(line, s.t, 6);
    for (double v : s.axes) {
      line += ',';
      appendNumber(line, v);
    }
    if (with_temperature_) {
      line += ',';
      if (s.hasTemperature()) {
        appendFixed(line, static_cast<double>(s.temperature), 3);
      } else {
        line += "nan";
      }
    }
    // SampleFlags (saturated, gap), so that a replay or `calibrate` sees them as recorded.
    char flags[16];
    const auto flags_end = std::to_chars(flags, flags + sizeof flags, s.flags).ptr;
    line += ',';
    line.append(flags, flags_end);
    line += '\n';
    if (std::fwrite(line.data(), 1, line.size(), file_.get()) != line.size()) {
      return Error{"cannot write recording '" + path_ + "': " + std::strerror(errno) +
                   " (disk full?); the samples so far are in the file"};
    }
    ++written_;
  }
  return Ok{};
}

Status CsvRecorder::close() {
  if (!file_) return Ok{};
  std::FILE* f = file_.release();
  const bool failed = std::fflush(f) != 0 || std::ferror(f) != 0;
  const int err = errno;
  const bool close_failed = std::fclose(f) != 0;
  if (failed || close_failed) {
    return Error{"cannot finish recording '" + path_ + "': " + std::strerror(err) +
                 " (disk full?)"};
  }
  return Ok{};
}

namespace {

std::string trim(std::string s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

bool toDouble(const std::string& s, double& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc{} && p == end;
}

}  // namespace

RecordingHeader readRecordingHeader(std::istream& in) {
  RecordingHeader header;
  std::string line;
  while (in.peek() == '#' && std::getline(in, line)) {
    const std::string body = trim(line.substr(1));
    if (body == "icocal recording") {
      header.found = true;
      continue;
    }
    const auto colon = body.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(body.substr(0, colon));
    const std::string value = trim(body.substr(colon + 1));
    DeviceInfo& info = header.info;
    double number = 0.0;
    if (key == "device") {
      info.name = value;
    } else if (key == "serial") {
      info.serial = value;
    } else if (key == "profile") {
      info.profile = value;
    } else if (key == "units") {
      info.units = trim(value.substr(0, value.find(" (")));
    } else if (key == "vid_pid") {
      unsigned vid = 0, pid = 0;
      if (std::sscanf(value.c_str(), "%x:%x", &vid, &pid) == 2) {
        info.vid = static_cast<std::uint16_t>(vid);
        info.pid = static_cast<std::uint16_t>(pid);
      }
    } else if (key == "sensitivity_per_g" && toDouble(value, number) && number > 0.0) {
      info.input.sensitivity = number;
    } else if (key == "range_g" && (value == "inf" || toDouble(value, number))) {
      info.input.range_g = value == "inf" ? INFINITY : number;
    } else if (key == "rate_hz" && toDouble(value, number) && number > 0.0) {
      info.rate_hz = number;
    } else if (key == "pose_error_mg" && toDouble(value, number) && number >= 0.0) {
      info.pose_error_g = number / 1000.0;
    } else if (key == "zero") {
      std::istringstream parts(value);
      std::string part;
      for (int i = 0; i < 3 && std::getline(parts, part, ','); ++i) {
        if (toDouble(trim(part), number)) info.input.zero[i] = number;
      }
    }
  }
  return header;
}

}  // namespace icocal
