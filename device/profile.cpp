// Loading and validating device profiles (nlohmann-json). Every error names the file and the
// JSON field, and says what was expected.
#include "device/profile.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace icocal {

using nlohmann::json;

int ReportField::size() const {
  switch (type) {
    case FieldType::Int8:
    case FieldType::UInt8:
      return 1;
    case FieldType::Int16:
    case FieldType::UInt16:
      return 2;
    case FieldType::Int32:
    case FieldType::UInt32:
      return 4;
  }
  return 0;
}

InputUnits DeviceProfile::inputUnits() const {
  InputUnits u;
  u.sensitivity = sensitivity;
  u.zero = zero;
  u.range_g = range_g;
  return u;
}

void DeviceProfile::describe(DeviceInfo& info) const {
  info.profile = name;
  info.units = units;
  info.input = inputUnits();
  info.rate_hz = rate_hz;
  info.noise_g = noiseG();
  info.pose_error_g = pose_error_g;
}

double DeviceProfile::noiseG() const {
  const double bandwidth = bandwidth_hz > 0.0 ? bandwidth_hz : rate_hz / 2.0;
  return noise_density_g * std::sqrt(bandwidth);
}

namespace {

// Thrown inside the parser only, turned into an Error at parseProfile's boundary.
struct ProfileFieldError {
  std::string field;
  std::string what;
};

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw ProfileFieldError{field, what};
}

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

const json* member(const json& obj, const std::string& parent, const char* key, bool required) {
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) fail(join(parent, key), "is missing");
    return nullptr;
  }
  return &*it;
}

std::int64_t integerIn(const json& v, const std::string& field, std::int64_t lo, std::int64_t hi) {
  std::int64_t value = 0;
  if (v.is_number_integer()) {
    value = v.get<std::int64_t>();
  } else if (v.is_string()) {  // hex strings like "0x1209" or "1209" for ids
    const std::string s = v.get<std::string>();
    char* end = nullptr;
    errno = 0;
    value = std::strtoll(s.c_str(), &end, 16);  // "0x1209" and "1209" are both hex
    if (s.empty() || *end != '\0' || errno != 0) fail(field, "must be a hex string or an integer");
  } else {
    fail(field, "must be an integer");
  }
  if (value < lo || value > hi) {
    fail(field, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + " (got " +
                    std::to_string(value) + ")");
  }
  return value;
}

std::int64_t getInt(const json& obj, const std::string& parent, const char* key, std::int64_t lo,
                    std::int64_t hi, std::int64_t fallback, bool required = false) {
  const json* v = member(obj, parent, key, required);
  if (!v) return fallback;
  if (!v->is_number_integer()) fail(join(parent, key), "must be an integer");
  return integerIn(*v, join(parent, key), lo, hi);
}

double getNumber(const json& obj, const std::string& parent, const char* key, double fallback,
                 bool required, bool positive) {
  const json* v = member(obj, parent, key, required);
  if (!v) return fallback;
  if (!v->is_number()) fail(join(parent, key), "must be a number");
  const double x = v->get<double>();
  if (!std::isfinite(x)) fail(join(parent, key), "must be finite");
  if (positive && !(x > 0.0)) fail(join(parent, key), "must be greater than 0");
  return x;
}

std::string getString(const json& obj, const std::string& parent, const char* key,
                      const std::string& fallback, bool required = false) {
  const json* v = member(obj, parent, key, required);
  if (!v) return fallback;
  if (!v->is_string()) fail(join(parent, key), "must be a string");
  return v->get<std::string>();
}

const json& getObject(const json& v, const std::string& field) {
  if (!v.is_object()) fail(field, "must be an object");
  return v;
}

FieldType parseFieldType(const std::string& s, const std::string& field) {
  if (s == "int8") return FieldType::Int8;
  if (s == "uint8") return FieldType::UInt8;
  if (s == "int16") return FieldType::Int16;
  if (s == "uint16") return FieldType::UInt16;
  if (s == "int32") return FieldType::Int32;
  if (s == "uint32") return FieldType::UInt32;
  fail(field, "must be one of int8, uint8, int16, uint16, int32, uint32 (got \"" + s + "\")");
}

ReportField parseField(const json& v, const std::string& field, int limit,
                       const char* default_type) {
  getObject(v, field);
  ReportField f;
  f.offset = static_cast<int>(getInt(v, field, "offset", 0, limit - 1, 0, true));
  f.type = parseFieldType(getString(v, field, "type", default_type), join(field, "type"));
  const std::string endian = getString(v, field, "endian", "little");
  if (endian != "little" && endian != "big") {
    fail(join(field, "endian"), "must be \"little\" or \"big\" (got \"" + endian + "\")");
  }
  f.big_endian = endian == "big";
  if (f.offset + f.size() > limit) {
    fail(field, "runs past the end (offset " + std::to_string(f.offset) + " + " +
                    std::to_string(f.size()) + " bytes > " + std::to_string(limit) + ")");
  }
  return f;
}

std::vector<std::uint8_t> parseHex(const std::string& text, const std::string& field) {
  std::vector<std::uint8_t> bytes;
  std::string digits;
  for (char c : text) {
    if (c == ' ' || c == ':' || c == '-') continue;
    if (!std::isxdigit(static_cast<unsigned char>(c))) {
      fail(field,
           "must be hex bytes like \"02 01 64 00\" (bad character '" + std::string(1, c) + "')");
    }
    digits += c;
  }
  if (digits.size() % 2 != 0) fail(field, "has an odd number of hex digits");
  for (std::size_t i = 0; i < digits.size(); i += 2) {
    bytes.push_back(static_cast<std::uint8_t>(std::stoul(digits.substr(i, 2), nullptr, 16)));
  }
  return bytes;
}

DeviceCommand parseCommand(const json& v, const std::string& field, Transport transport) {
  getObject(v, field);
  DeviceCommand c;
  const std::string type = getString(v, field, "type", "", true);
  if (type == "hid_output") {
    c.kind = DeviceCommand::Kind::HidOutput;
  } else if (type == "hid_feature") {
    c.kind = DeviceCommand::Kind::HidFeature;
  } else if (type == "usb_control") {
    c.kind = DeviceCommand::Kind::UsbControl;
  } else if (type == "usb_bulk_out") {
    c.kind = DeviceCommand::Kind::UsbBulkOut;
  } else if (type == "serial") {
    c.kind = DeviceCommand::Kind::SerialText;
  } else {
    fail(join(field, "type"),
         "must be hid_output, hid_feature, usb_control, usb_bulk_out or serial (got \"" + type +
             "\")");
  }
  const bool hid =
      c.kind == DeviceCommand::Kind::HidOutput || c.kind == DeviceCommand::Kind::HidFeature;
  const bool usb =
      c.kind == DeviceCommand::Kind::UsbControl || c.kind == DeviceCommand::Kind::UsbBulkOut;
  if ((hid && transport != Transport::Hid) || (usb && transport != Transport::Usb) ||
      (c.kind == DeviceCommand::Kind::SerialText && transport != Transport::Serial)) {
    fail(join(field, "type"),
         "\"" + type + "\" does not fit transport " + std::string(transportName(transport)));
  }
  if (c.kind == DeviceCommand::Kind::SerialText) {
    const std::string text = getString(v, field, "text", "", true);
    c.bytes.assign(text.begin(), text.end());
  } else {
    c.bytes =
        parseHex(getString(v, field, "data", "", !usb || c.kind == DeviceCommand::Kind::UsbBulkOut),
                 join(field, "data"));
  }
  if (hid && c.bytes.empty()) fail(join(field, "data"), "must hold at least the report id byte");
  if (c.kind == DeviceCommand::Kind::UsbControl) {
    c.request_type =
        static_cast<std::uint8_t>(getInt(v, field, "request_type", 0, 255, 0x40, true));
    c.request = static_cast<std::uint8_t>(getInt(v, field, "request", 0, 255, 0, true));
    c.value = static_cast<std::uint16_t>(getInt(v, field, "value", 0, 65535, 0));
    c.index = static_cast<std::uint16_t>(getInt(v, field, "index", 0, 65535, 0));
    if ((c.request_type & 0x80) != 0) {
      fail(join(field, "request_type"), "must be host-to-device (bit 7 clear) for a command");
    }
  }
  if (c.kind == DeviceCommand::Kind::UsbBulkOut) {
    c.endpoint = static_cast<std::uint8_t>(getInt(v, field, "endpoint", 1, 15, 2));
  }
  c.delay_ms = static_cast<int>(getInt(v, field, "delay_ms", 0, 5000, 0));
  return c;
}

std::vector<DeviceCommand> parseCommands(const json& obj, const char* key, Transport transport) {
  std::vector<DeviceCommand> out;
  const json* v = member(obj, "", key, false);
  if (!v) return out;
  if (!v->is_array()) fail(key, "must be an array of commands");
  for (std::size_t i = 0; i < v->size(); ++i) {
    out.push_back(
        parseCommand((*v)[i], std::string(key) + "[" + std::to_string(i) + "]", transport));
  }
  return out;
}

ReportLayout parseReport(const json& v) {
  const std::string f = "report";
  getObject(v, f);
  ReportLayout r;
  r.length = static_cast<int>(getInt(v, f, "length", 1, 1024, 64, true));
  r.report_id = static_cast<int>(getInt(v, f, "id", -1, 255, -1));
  if (const json* seq = member(v, f, "sequence", false)) {
    r.sequence = parseField(*seq, f + ".sequence", r.length, "uint16");
    if (r.sequence.type != FieldType::UInt8 && r.sequence.type != FieldType::UInt16 &&
        r.sequence.type != FieldType::UInt32) {
      fail(f + ".sequence.type", "must be unsigned (uint8, uint16 or uint32)");
    }
    const std::string counts = getString(*seq, f + ".sequence", "counts", "frames");
    if (counts != "frames" && counts != "reports") {
      fail(f + ".sequence.counts", "must be \"frames\" or \"reports\"");
    }
    r.sequence_counts_frames = counts == "frames";
  }
  if (const json* fc = member(v, f, "frame_count", false)) {
    r.frame_count = parseField(*fc, f + ".frame_count", r.length, "uint8");
  }
  const json* frames = member(v, f, "frames", false);
  if (frames) {
    getObject(*frames, f + ".frames");
    r.frames_offset =
        static_cast<int>(getInt(*frames, f + ".frames", "offset", 0, r.length - 1, 0, true));
    r.frame_stride =
        static_cast<int>(getInt(*frames, f + ".frames", "stride", 1, r.length, 6, true));
    r.max_frames = static_cast<int>(getInt(*frames, f + ".frames", "max", 1, 256, 1));
  } else {
    r.frames_offset = 0;
    r.frame_stride = r.length;
    r.max_frames = 1;
  }
  if (r.frames_offset + r.frame_stride * r.max_frames > r.length) {
    fail(f + ".frames", std::to_string(r.max_frames) + " frames of " +
                            std::to_string(r.frame_stride) + " bytes from offset " +
                            std::to_string(r.frames_offset) + " do not fit in " +
                            std::to_string(r.length) + " bytes");
  }
  const json* axes = member(v, f, "axes", true);
  if (!axes->is_array() || axes->size() != 3) fail(f + ".axes", "must be an array of 3 fields");
  for (std::size_t i = 0; i < 3; ++i) {
    r.axes[i] =
        parseField((*axes)[i], f + ".axes[" + std::to_string(i) + "]", r.frame_stride, "int16");
  }
  if (const json* order = member(v, f, "axis_order", false)) {
    if (!order->is_array() || order->size() != 3) fail(f + ".axis_order", "must be 3 integers");
    std::array<bool, 3> used{false, false, false};
    for (std::size_t i = 0; i < 3; ++i) {
      const int k = static_cast<int>(
          integerIn((*order)[i], f + ".axis_order[" + std::to_string(i) + "]", 0, 2));
      if (used[static_cast<std::size_t>(k)]) {
        fail(f + ".axis_order", "must be a permutation of 0, 1, 2");
      }
      used[static_cast<std::size_t>(k)] = true;
      r.axis_order[i] = k;
    }
  }
  if (const json* sign = member(v, f, "axis_sign", false)) {
    if (!sign->is_array() || sign->size() != 3) fail(f + ".axis_sign", "must be 3 of 1 or -1");
    for (std::size_t i = 0; i < 3; ++i) {
      const json& s = (*sign)[i];
      if (!s.is_number_integer() || (s.get<int>() != 1 && s.get<int>() != -1)) {
        fail(f + ".axis_sign[" + std::to_string(i) + "]", "must be 1 or -1");
      }
      r.axis_sign[i] = s.get<int>();
    }
  }
  if (const json* temp = member(v, f, "temperature", false)) {
    const std::string tf = f + ".temperature";
    r.temperature = parseField(*temp, tf, r.length, "int16");
    r.temperature_scale = getNumber(*temp, tf, "scale", 1.0, false, false);
    r.temperature_offset = getNumber(*temp, tf, "offset_c", 0.0, false, false);
    if (const json* invalid = member(*temp, tf, "invalid", false)) {
      if (!invalid->is_number_integer()) fail(tf + ".invalid", "must be an integer");
      r.has_temperature_invalid = true;
      r.temperature_invalid = invalid->get<std::int64_t>();
    }
  }
  return r;
}

}  // namespace

Result<DeviceProfile> parseProfile(std::string_view json_text, const std::string& file_name) {
  const std::string where = "device profile '" + file_name + "'";
  json doc;
  try {
    doc = json::parse(json_text.begin(), json_text.end());
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a huge number
    return Error{where + " is not valid JSON: " + e.what() + "; fix the file or remove it"};
  }
  try {
    if (!doc.is_object()) fail("(top level)", "must be an object");
    DeviceProfile p;
    p.file = file_name;
    p.name = getString(doc, "", "name", "", true);
    if (p.name.empty()) fail("name", "must not be empty");
    p.description = getString(doc, "", "description", p.name);
    const std::string transport = getString(doc, "", "transport", "", true);
    if (transport == "hid") {
      p.transport = Transport::Hid;
    } else if (transport == "usb") {
      p.transport = Transport::Usb;
    } else if (transport == "serial") {
      p.transport = Transport::Serial;
    } else {
      fail("transport", "must be \"hid\", \"usb\" or \"serial\" (got \"" + transport + "\")");
    }
    const bool binary = p.transport != Transport::Serial;
    if (const json* vid = member(doc, "", "vid", binary)) {
      p.vid = static_cast<std::uint16_t>(integerIn(*vid, "vid", 0, 0xffff));
    }
    if (const json* pid = member(doc, "", "pid", binary)) {
      p.pid = static_cast<std::uint16_t>(integerIn(*pid, "pid", 0, 0xffff));
    }
    if (binary && (p.vid == 0 || p.pid == 0)) fail(p.vid == 0 ? "vid" : "pid", "must not be 0");
    if (p.transport == Transport::Usb) {
      p.interface_number = static_cast<int>(getInt(doc, "", "interface", 0, 255, 0));
      p.in_endpoint = static_cast<std::uint8_t>(
          integerIn(member(doc, "", "in_endpoint", false) ? doc["in_endpoint"] : json(0x81),
                    "in_endpoint", 0x81, 0x8f));
      const std::string kind = getString(doc, "", "in_transfer", "bulk");
      if (kind != "bulk" && kind != "interrupt") {
        fail("in_transfer", "must be \"bulk\" or \"interrupt\"");
      }
      p.interrupt = kind == "interrupt";
    }
    if (binary) {
      p.report = parseReport(*member(doc, "", "report", true));
    } else {
      const std::string format = getString(doc, "", "line_format", "auto");
      if (format == "auto") {
        p.line_format = LineFormat::Auto;
      } else if (format == "raw") {
        p.line_format = LineFormat::Raw;
      } else if (format == "xyz") {
        p.line_format = LineFormat::Xyz;
      } else if (format == "txyz") {
        p.line_format = LineFormat::Txyz;
      } else {
        fail("line_format", "must be auto, raw, xyz or txyz (got \"" + format + "\")");
      }
      p.baud = static_cast<int>(getInt(doc, "", "baud", 300, 4000000, 115200));
      p.time_scale = getNumber(doc, "", "time_scale", 1.0, false, true);
    }
    p.units = getString(doc, "", "units", "counts");
    p.sensitivity = getNumber(doc, "", "sensitivity_per_g", 0.0, true, true);
    if (const json* zero = member(doc, "", "zero", false)) {
      if (!zero->is_array() || zero->size() != 3) fail("zero", "must be 3 numbers");
      for (std::size_t i = 0; i < 3; ++i) {
        if (!(*zero)[i].is_number()) fail("zero[" + std::to_string(i) + "]", "must be a number");
        p.zero[static_cast<Eigen::Index>(i)] = (*zero)[i].get<double>();
      }
    }
    p.range_g = getNumber(doc, "", "range_g", 0.0, true, true);
    p.rate_hz = getNumber(doc, "", "rate_hz", 0.0, true, true);
    // Noise (optional): the datasheet's density; the stillness threshold follows from it.
    p.noise_density_g = getNumber(doc, "", "noise_ug_per_sqrt_hz", 0.0, false, true) * 1e-6;
    p.bandwidth_hz = getNumber(doc, "", "bandwidth_hz", 0.0, false, true);
    if (p.noise_density_g > 0.01) fail("noise_ug_per_sqrt_hz", "must be at most 10000 µg/√Hz");
    // Per-pose model error (optional): the datasheet's nonlinearity or a measured figure.
    p.pose_error_g = getNumber(doc, "", "pose_error_mg", 2.0, false, false) * 1e-3;
    if (!(p.pose_error_g >= 0.0 && p.pose_error_g <= 0.05))
      fail("pose_error_mg", "must be 0–50 mg (a MEMS part: 1–3)");
    p.start = parseCommands(doc, "start", p.transport);
    p.stop = parseCommands(doc, "stop", p.transport);
    return p;
  } catch (const ProfileFieldError& e) {
    return Error{where + ": field `" + e.field + "` " + e.what};
  } catch (const json::exception& e) {
    return Error{where + ": " + e.what()};
  }
}

Result<DeviceProfile> loadProfile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot read device profile '" + path + "': " + std::strerror(errno)};
  // The cap: a profile is a few kB; a larger file is not one, and is not read whole.
  std::string text;
  char buffer[1 << 14];
  while (in.read(buffer, sizeof buffer), in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxProfileBytes) {
      return Error{"device profile '" + path + "' is larger than " +
                   std::to_string(kMaxProfileBytes >> 10) +
                   " KiB, far more than any profile (a few kB): it is not a device profile; "
                   "move it out of the profile directory"};
    }
  }
  return parseProfile(text, path);
}

const DeviceProfile* ProfileSet::find(Transport transport, std::uint16_t vid,
                                      std::uint16_t pid) const {
  for (const DeviceProfile& p : profiles) {
    if (p.transport == transport && p.vid == vid && p.pid == pid && vid != 0) return &p;
  }
  for (const DeviceProfile& p : profiles) {
    if (p.transport == transport && p.vid == 0 && p.pid == 0) return &p;
  }
  return nullptr;
}

const DeviceProfile* ProfileSet::byName(std::string_view name) const {
  for (const DeviceProfile& p : profiles) {
    if (p.name == name || std::filesystem::path(p.file).stem() == name) return &p;
  }
  return nullptr;
}

ProfileSet loadProfiles(const std::string& dir) {
  ProfileSet set;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    set.problems.push_back(Error{"device profile directory '" + dir +
                                 "' does not exist; set ICOCAL_PROFILE_DIR to the folder with "
                                 "the *.json profiles"});
    return set;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    auto profile = loadProfile(file.string());
    if (!profile) {
      set.problems.push_back(profile.error());
    } else if (set.byName(profile->name)) {
      set.problems.push_back(Error{"device profile '" + file.string() + "': name '" +
                                   profile->name + "' is already used by another profile"});
    } else {
      set.profiles.push_back(std::move(profile).value());
    }
  }
  return set;
}

std::string profileDirectory(const SourceOptions& options) {
  if (!options.profile_dir.empty()) return options.profile_dir;
  if (const char* env = std::getenv("ICOCAL_PROFILE_DIR"); env && *env) return env;
  // An installed program: <prefix>/bin/icocal reads <prefix>/share/icocal/profiles.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        (exe.parent_path() / ICOCAL_INSTALLED_PROFILE_DIR).lexically_normal();
    if (std::filesystem::is_directory(installed, ec)) return installed.string();
  }
  return ICOCAL_PROFILE_DIR;  // a build tree: the profiles in the sources
}

Result<DeviceProfile> resolveProfile(const SourceOptions& options, Transport transport,
                                     std::uint16_t vid, std::uint16_t pid) {
  if (!options.profile.empty() &&
      (options.profile.find('/') != std::string::npos || options.profile.ends_with(".json"))) {
    auto p = loadProfile(options.profile);
    if (!p) return p.error();
    if (p->transport != transport) {
      return Error{"device profile '" + options.profile + "' is for " +
                   transportName(p->transport) + ", not " + transportName(transport)};
    }
    return p;
  }
  const std::string dir = profileDirectory(options);
  ProfileSet set = loadProfiles(dir);
  const DeviceProfile* found =
      options.profile.empty() ? set.find(transport, vid, pid) : set.byName(options.profile);
  if (found) {
    if (found->transport != transport) {
      return Error{"device profile '" + found->name + "' is for " +
                   transportName(found->transport) + ", not " + transportName(transport)};
    }
    return *found;
  }
  char ids[16];
  std::snprintf(ids, sizeof ids, "%04x:%04x", vid, pid);
  std::string message = options.profile.empty()
                            ? "no device profile for " + std::string(transportName(transport)) +
                                  " device " + ids + " in '" + dir + "'"
                            : "no device profile named '" + options.profile + "' in '" + dir + "'";
  message += "; write one (see docs/device-protocol.md, \"Profiles\")";
  for (const Error& e : set.problems) message += "\n  (skipped: " + e.message + ")";
  return Error{message};
}

}  // namespace icocal
