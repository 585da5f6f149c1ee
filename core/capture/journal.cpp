// Session journal: JSON lines, fsynced per change (see journal.hpp).
#include "core/capture/journal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/capture/durable.hpp"

namespace icocal {

using nlohmann::json;

namespace {

std::string systemError() {
  return std::strerror(errno);
}

// NaN/Inf as null; everything else as a number (nlohmann prints the shortest round-trip form).
json number(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

// Reads a field that must be a number (or null, read as `null_value`).
Result<double> getNumber(const json& j, const char* key, double null_value, bool required) {
  const auto it = j.find(key);
  if (it == j.end()) {
    if (required) return Error{std::string("missing field '") + key + "'"};
    return null_value;
  }
  if (it->is_null()) return null_value;
  if (!it->is_number()) return Error{std::string("field '") + key + "' is not a number"};
  return it->get<double>();
}

Result<Vec3> getVec3(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) {
    return Error{std::string("field '") + key + "' is not an array of 3 numbers"};
  }
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!(*it)[static_cast<std::size_t>(i)].is_number()) {
      return Error{std::string("field '") + key + "' is not an array of 3 numbers"};
    }
    v[i] = (*it)[static_cast<std::size_t>(i)].get<double>();
  }
  return v;
}

std::string getString(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

json vec3(const Vec3& v) {
  return json::array({v.x(), v.y(), v.z()});
}

}  // namespace

json toJson(const Observation& o) {
  json cov = json::array();
  for (int r = 0; r < 3; ++r) cov.push_back(vec3(o.covariance.row(r).transpose()));
  return json{{"mean", vec3(o.mean)},     {"covariance", cov},
              {"samples", o.samples},     {"t_start", number(o.t_start)},
              {"t_end", number(o.t_end)}, {"temperature", number(o.temperature)},
              {"target", o.target}};
}

Result<Observation> observationFromJson(const json& j) {
  if (!j.is_object()) return Error{"an observation is not a JSON object"};
  Observation o;
  auto mean = getVec3(j, "mean");
  if (!mean) return mean.error();
  o.mean = *mean;
  const auto cov = j.find("covariance");
  if (cov == j.end() || !cov->is_array() || cov->size() != 3) {
    return Error{"field 'covariance' is not a 3×3 array"};
  }
  for (std::size_t r = 0; r < 3; ++r) {
    const json& row = (*cov)[r];
    if (!row.is_array() || row.size() != 3) return Error{"field 'covariance' is not a 3×3 array"};
    for (std::size_t c = 0; c < 3; ++c) {
      if (!row[c].is_number()) return Error{"field 'covariance' is not a 3×3 array"};
      o.covariance(static_cast<int>(r), static_cast<int>(c)) = row[c].get<double>();
    }
  }
  const auto samples = j.find("samples");
  if (samples == j.end() || !samples->is_number_unsigned()) {
    return Error{"field 'samples' is not a count"};
  }
  o.samples = samples->get<std::size_t>();
  auto t0 = getNumber(j, "t_start", NAN, true);
  auto t1 = getNumber(j, "t_end", NAN, true);
  auto temp = getNumber(j, "temperature", NAN, false);
  if (!t0) return t0.error();
  if (!t1) return t1.error();
  if (!temp) return temp.error();
  o.t_start = *t0;
  o.t_end = *t1;
  o.temperature = *temp;
  const auto target = j.find("target");
  if (target == j.end() || !target->is_number_integer()) {
    return Error{"field 'target' is not an integer"};
  }
  o.target = target->get<int>();
  if (o.target != kFreePose && (o.target < 0 || o.target >= kTargetCount)) {
    return Error{"field 'target' is not -1 (free) or 0..11"};
  }
  return o;
}

json toJson(const SensorIdentity& d) {
  return json{{"name", d.name},
              {"transport", d.transport},
              {"vid", d.vid},
              {"pid", d.pid},
              {"serial", d.serial},
              {"profile", d.profile},
              {"units", d.units},
              {"sensitivity", d.input.sensitivity},
              {"zero", vec3(d.input.zero)},
              {"range_g", number(d.input.range_g)},
              {"rate_hz", number(d.rate_hz)}};
}

Result<SensorIdentity> sensorIdentityFromJson(const json& j) {
  if (!j.is_object()) return Error{"the device is not a JSON object"};
  SensorIdentity d;
  d.name = getString(j, "name");
  d.transport = getString(j, "transport");
  d.serial = getString(j, "serial");
  d.profile = getString(j, "profile");
  d.units = getString(j, "units");
  auto vid = getNumber(j, "vid", 0, false);
  auto pid = getNumber(j, "pid", 0, false);
  auto sens = getNumber(j, "sensitivity", NAN, true);
  auto zero = getVec3(j, "zero");
  auto range = getNumber(j, "range_g", INFINITY, false);
  auto rate = getNumber(j, "rate_hz", NAN, false);
  for (const auto* r : {&vid, &pid, &sens, &range, &rate}) {
    if (!*r) return r->error();
  }
  if (!zero) return zero.error();
  if (!(*sens != 0.0) || !std::isfinite(*sens)) return Error{"field 'sensitivity' is not usable"};
  if (!(*vid >= 0 && *vid <= 65535 && *pid >= 0 && *pid <= 65535)) {
    return Error{"fields 'vid' and 'pid' must be 0..65535"};
  }
  d.vid = static_cast<std::uint16_t>(*vid);
  d.pid = static_cast<std::uint16_t>(*pid);
  d.input.sensitivity = *sens;
  d.input.zero = *zero;
  d.input.range_g = *range;
  d.rate_hz = *rate;
  return d;
}

json toJson(const SessionOptions& o) {
  const StillnessOptions& s = o.stillness;
  const VerdictThresholds& v = o.verdict;
  return json{{"stillness",
               {{"window_s", s.window_s},
                {"max_sd_g", s.max_sd_g},
                {"hold_s", s.hold_s},
                {"max_gap_s", s.max_gap_s},
                {"onset_trim_s", s.onset_trim_s}}},
              {"mode", toString(o.mode)},
              {"target_tolerance_deg", o.target_tolerance_deg},
              {"uncalibrated_tolerance_deg", o.uncalibrated_tolerance_deg},
              {"fit",
               {{"method", toString(o.fit.method)},
                {"max_iterations", o.fit.max_iterations},
                {"tolerance", o.fit.tolerance},
                {"fallback_sigma_g", o.fit.fallback_sigma_g},
                {"pose_model_error_g", o.fit.pose_model_error_g}}},
              {"verdict",
               {{"min_d_efficiency", v.min_d_efficiency},
                {"max_residual_rms_mg", v.max_residual_rms_mg},
                {"max_scale_stderr", v.max_scale_stderr},
                {"max_offset_stderr_g", v.max_offset_stderr_g},
                {"reject_outliers", v.reject_outliers},
                {"max_temperature_span_c", v.max_temperature_span_c},
                {"outlier_family_alpha", v.outliers.family_alpha},
                {"outlier_prior_dof", v.outliers.prior_dof}}}};
}

Result<SessionOptions> sessionOptionsFromJson(const json& j) {
  if (!j.is_object()) return Error{"the settings are not a JSON object"};
  SessionOptions o;
  // Each number: present → read; absent → the default (files from older versions).
  auto read = [](const json& obj, const char* key, double& into) -> Status {
    if (!obj.is_object()) return Ok{};
    auto r = getNumber(obj, key, into, false);
    if (!r) return r.error();
    into = *r;
    return Ok{};
  };
  const json empty = json::object();
  const json& s = j.contains("stillness") ? j["stillness"] : empty;
  const json& f = j.contains("fit") ? j["fit"] : empty;
  const json& v = j.contains("verdict") ? j["verdict"] : empty;
  double max_iterations = o.fit.max_iterations;
  for (auto st :
       {read(s, "window_s", o.stillness.window_s), read(s, "max_sd_g", o.stillness.max_sd_g),
        read(s, "hold_s", o.stillness.hold_s), read(s, "max_gap_s", o.stillness.max_gap_s),
        read(s, "onset_trim_s", o.stillness.onset_trim_s),
        read(j, "target_tolerance_deg", o.target_tolerance_deg),
        read(j, "uncalibrated_tolerance_deg", o.uncalibrated_tolerance_deg),
        read(f, "max_iterations", max_iterations),
        read(f, "pose_model_error_g", o.fit.pose_model_error_g),
        read(v, "max_temperature_span_c", o.verdict.max_temperature_span_c),
        read(v, "outlier_family_alpha", o.verdict.outliers.family_alpha),
        read(v, "outlier_prior_dof", o.verdict.outliers.prior_dof),
        read(f, "tolerance", o.fit.tolerance), read(f, "fallback_sigma_g", o.fit.fallback_sigma_g),
        read(v, "min_d_efficiency", o.verdict.min_d_efficiency),
        read(v, "max_residual_rms_mg", o.verdict.max_residual_rms_mg),
        read(v, "max_scale_stderr", o.verdict.max_scale_stderr),
        read(v, "max_offset_stderr_g", o.verdict.max_offset_stderr_g)}) {
    if (!st) return Error{"settings: " + st.error().message};
  }
  if (!(max_iterations >= 1 && max_iterations <= 1e6)) {
    return Error{"settings: fit.max_iterations must be 1..1000000"};
  }
  o.fit.max_iterations = static_cast<int>(max_iterations);
  if (!(o.fit.pose_model_error_g >= 0.0 && o.fit.pose_model_error_g < 0.1) ||
      !(o.verdict.outliers.family_alpha > 0.0 && o.verdict.outliers.family_alpha < 0.5) ||
      !(o.verdict.outliers.prior_dof >= 0.0)) {
    return Error{
        "settings: fit.pose_model_error_g must be 0..0.1 g, verdict.outlier_family_alpha "
        "0..0.5 and verdict.outlier_prior_dof ≥ 0"};
  }
  if (!(o.stillness.window_s > 0.0 && o.stillness.hold_s > 0.0 && o.stillness.max_sd_g > 0.0)) {
    return Error{"settings: the stillness window, hold time and threshold must be positive"};
  }
  const std::string mode = getString(j, "mode");
  if (mode == "manual")
    o.mode = CaptureMode::kManual;
  else if (mode == "auto" || mode.empty())
    o.mode = CaptureMode::kAuto;
  else
    return Error{"settings: unknown capture mode '" + mode + "'"};
  const std::string method = getString(f, "method");
  if (!method.empty()) {
    const auto m = parseFitMethod(method);
    if (!m) return Error{"settings: unknown fit method '" + method + "'"};
    o.fit.method = *m;
  }
  if (v.is_object() && v.contains("reject_outliers") && v["reject_outliers"].is_boolean()) {
    o.verdict.reject_outliers = v["reject_outliers"].get<bool>();
  }
  return o;
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

Status Journal::writeLine(const std::string& line) {
  const char* p = line.data();
  std::size_t left = line.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Error{"Could not write the session file " + path_ + ": " + systemError() +
                   ". The pose is kept in memory; free disk space or save the session elsewhere."};
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd_) != 0) {
    return Error{"Could not flush the session file " + path_ + " to disk: " + systemError() + "."};
  }
  return Ok{};
}

Result<std::unique_ptr<Journal>> Journal::create(const std::string& path,
                                                 const SensorIdentity& device,
                                                 const SessionOptions& options) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) {
      return Error{"The session file " + path +
                   " already exists: reopen it to continue that "
                   "session, or choose another name."};
    }
    return Error{"Could not create the session file " + path + ": " + systemError() + "."};
  }
  std::unique_ptr<Journal> journal(new Journal(path, fd));
  json header{{"format", kJournalFormat},
              {"version", kJournalVersion},
              {"icocal", ICOCAL_VERSION},
              {"device", toJson(device)},
              {"settings", toJson(options)}};
  auto st = journal->writeLine(header.dump() + "\n");
  if (!st) return st.error();
  syncParentDirectory(path);  // the new directory entry, durable too
  return journal;
}

Result<std::unique_ptr<Journal>> Journal::append(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_APPEND | O_CLOEXEC);
  if (fd < 0) return Error{"Could not open the session file " + path + ": " + systemError() + "."};
  std::unique_ptr<Journal> journal(new Journal(path, fd));
  // Cut a last line that has no line end (a write interrupted by a crash), so the next line
  // starts on its own.
  struct stat st {};
  if (::fstat(fd, &st) != 0) return Error{"Could not read the session file " + path + "."};
  off_t end = st.st_size;
  char c = '\n';
  while (end > 0) {
    if (::pread(fd, &c, 1, end - 1) != 1) return Error{"Could not read the session file " + path};
    if (c == '\n') break;
    --end;
  }
  if (end != st.st_size) {
    if (::ftruncate(fd, end) != 0 || ::fsync(fd) != 0) {
      return Error{"Could not repair the truncated last line of " + path + ": " + systemError()};
    }
  }
  return journal;
}

Status Journal::write(const JournalEntry& entry) {
  json j;
  switch (entry.op) {
    case JournalEntry::Op::kCapture:
      j = json{{"op", "capture"}, {"observation", toJson(entry.observation)}};
      break;
    case JournalEntry::Op::kUndo:
      j = json{{"op", "undo"}};
      break;
    case JournalEntry::Op::kRetake:
      j = json{{"op", "retake"}, {"target", entry.target}};
      break;
    case JournalEntry::Op::kClear:
      j = json{{"op", "clear"}};
      break;
  }
  return writeLine(j.dump() + "\n");
}

Result<JournalContents> Journal::read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"Could not open the session file " + path + ": " + systemError() + "."};
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  JournalContents contents;
  std::size_t pos = 0;
  std::size_t line_number = 0;
  bool have_header = false;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const bool terminated = nl != std::string::npos;
    const std::string line = text.substr(pos, terminated ? nl - pos : std::string::npos);
    pos = terminated ? nl + 1 : text.size();
    ++line_number;
    if (line.empty()) continue;
    const std::string where = path + " line " + std::to_string(line_number);
    if (!terminated) {
      // Cut short by a crash while writing: a line counts only once its line end is on disk
      // (it is written with it in one call and fsynced before the capture is reported).
      contents.truncated_last_line = true;
      break;
    }
    json j = json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      return Error{"The session file " + where +
                   " is not a JSON object; the file is damaged "
                   "there (the poses before it are intact)."};
    }
    if (!have_header) {
      if (getString(j, "format") != kJournalFormat) {
        return Error{"The file " + path +
                     " is not an icocal session file (its first line has "
                     "no \"format\": \"icocal-session\")."};
      }
      const auto version = j.find("version");
      if (version == j.end() || !version->is_number_integer() ||
          version->get<int>() > kJournalVersion) {
        return Error{"The session file " + path +
                     " is of a newer version than this icocal "
                     "reads; update icocal."};
      }
      auto device = sensorIdentityFromJson(j.value("device", json::object()));
      if (!device) return Error{where + ": " + device.error().message};
      auto options = sessionOptionsFromJson(j.value("settings", json::object()));
      if (!options) return Error{where + ": " + options.error().message};
      contents.device = std::move(*device);
      contents.options = *options;
      have_header = true;
      continue;
    }
    JournalEntry e;
    const std::string op = getString(j, "op");
    if (op == "capture") {
      auto o = observationFromJson(j.value("observation", json()));
      if (!o) return Error{where + ": " + o.error().message};
      e.op = JournalEntry::Op::kCapture;
      e.observation = *o;
    } else if (op == "undo") {
      e.op = JournalEntry::Op::kUndo;
    } else if (op == "retake") {
      e.op = JournalEntry::Op::kRetake;
      const auto t = j.find("target");
      if (t == j.end() || !t->is_number_integer()) return Error{where + ": retake without target"};
      e.target = t->get<int>();
    } else if (op == "clear") {
      e.op = JournalEntry::Op::kClear;
    } else {
      return Error{where + ": unknown operation '" + op + "'"};
    }
    contents.entries.push_back(std::move(e));
  }
  if (!have_header) return Error{"The session file " + path + " is empty (no header line)."};
  return contents;
}

}  // namespace icocal
