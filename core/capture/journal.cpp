// Session journal: JSON lines, fsynced per change (see journal.hpp).
#include "core/capture/journal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/capture/durable.hpp"
#include "core/model/number_text.hpp"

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

// Field checks. Each error names the field, says what it must be and what it was; nothing is
// cast before it is known to fit (nlohmann's get<int>() wraps 2^32 to 0).
std::string shown(const json& v) {
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

Error badField(const std::string& field, const std::string& must, const json& got) {
  return Error{"field '" + field + "' must be " + must + " (got " + shown(got) + ")"};
}

// A number (or null, read as `null_value`), with lo <= x <= hi (or lo < x when lo_open).
Result<double> getNumber(const json& j, const std::string& prefix, const char* key,
                         double null_value, bool required, double lo = -INFINITY,
                         double hi = INFINITY, bool lo_open = false) {
  const std::string field = prefix + key;
  const auto it = j.find(key);
  if (it == j.end()) {
    if (required) return Error{"missing field '" + field + "'"};
    return null_value;
  }
  if (it->is_null()) return null_value;
  if (!it->is_number()) return badField(field, "a number", *it);
  const double x = it->get<double>();
  const bool above = lo_open ? x > lo : x >= lo;
  if (!std::isfinite(x) || !above || x > hi) {
    auto text = [](double bound) {
      std::string t;
      appendShortest(t, bound);
      return t;
    };
    std::string must;
    if (lo_open) {
      must = "greater than " + text(lo) + (hi == INFINITY ? "" : " and at most " + text(hi));
    } else if (hi == INFINITY) {
      must = "at least " + text(lo);
    } else {
      must = "in " + text(lo) + ".." + text(hi);
    }
    return badField(field, must, *it);
  }
  return x;
}

// An integer in lo..hi, read as int64 only after the JSON says it is one.
Result<std::int64_t> getInteger(const json& j, const std::string& prefix, const char* key,
                                std::int64_t lo, std::int64_t hi) {
  const std::string field = prefix + key;
  const auto it = j.find(key);
  const std::string must = "an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
  if (it == j.end()) return Error{"missing field '" + field + "' (" + must + ")"};
  if (it->is_number_unsigned()) {
    const auto u = it->get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(hi)) return badField(field, must, *it);
    return static_cast<std::int64_t>(u);
  }
  if (!it->is_number_integer()) return badField(field, must, *it);
  const auto v = it->get<std::int64_t>();
  if (v < lo || v > hi) return badField(field, must, *it);
  return v;
}

Result<Vec3> getVec3(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) {
    return Error{std::string("field '") + key + "' is not an array of 3 numbers"};
  }
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const json& x = (*it)[static_cast<std::size_t>(i)];
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      return badField(std::string(key) + "[" + std::to_string(i) + "]", "a finite number", x);
    }
    v[i] = x.get<double>();
  }
  return v;
}

Result<int> getTarget(const json& j, const char* key) {
  auto t = getInteger(j, "", key, kFreePose, kTargetCount - 1);
  if (!t) {
    return Error{std::string("field '") + key + "' must be -1 (a free pose) or 0.." +
                 std::to_string(kTargetCount - 1) + " (a target)" +
                 (j.contains(key) ? " (got " + shown(j[key]) + ")" : " and is missing")};
  }
  return static_cast<int>(*t);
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
      const std::string field = "covariance[" + std::to_string(r) + "][" + std::to_string(c) + "]";
      if (!row[c].is_number() || !std::isfinite(row[c].get<double>())) {
        return badField(field, "a finite number", row[c]);
      }
      const double x = row[c].get<double>();
      if (r == c && x < 0.0) return badField(field, "at least 0 (a variance)", row[c]);
      o.covariance(static_cast<int>(r), static_cast<int>(c)) = x;
    }
  }
  // Up to 2^53: a count that a double (and so any JSON reader) holds exactly.
  auto samples = getInteger(j, "", "samples", 0, std::int64_t{1} << 53);
  if (!samples) return samples.error();
  o.samples = static_cast<std::size_t>(*samples);
  auto t0 = getNumber(j, "", "t_start", NAN, true);
  auto t1 = getNumber(j, "", "t_end", NAN, true);
  auto temp = getNumber(j, "", "temperature", NAN, false, -273.15, 1000.0);
  if (!t0) return t0.error();
  if (!t1) return t1.error();
  if (!temp) return temp.error();
  if (*t1 < *t0) {
    return Error{"field 't_end' (" + shown(j["t_end"]) + ") is before 't_start' (" +
                 shown(j["t_start"]) + ")"};
  }
  o.t_start = *t0;
  o.t_end = *t1;
  o.temperature = *temp;
  auto target = getTarget(j, "target");
  if (!target) return target.error();
  o.target = *target;
  return o;
}

json toJson(const RecordingBase& b) {
  json bouts = json::array();
  for (const Observation& o : b.bouts) bouts.push_back(toJson(o));
  json j{{"label", b.label},
         {"hours", number(b.hours)},
         {"bouts", bouts},
         {"top_up_targets", b.top_up_targets},
         {"d_efficiency", number(b.d_efficiency)}};
  if (b.has_temperature) {
    j["temperature"] = {{"k_g_per_c", vec3(b.k_g_per_c)},
                        {"k_stderr_g_per_c", vec3(b.k_stderr_g_per_c)},
                        {"reference_c", b.reference_c}};
  }
  return j;
}

Result<RecordingBase> recordingBaseFromJson(const json& j) {
  if (!j.is_object()) return Error{"a recording base is not a JSON object"};
  RecordingBase b;
  b.label = getString(j, "label");
  auto hours = getNumber(j, "", "hours", NAN, false, 0.0);
  if (!hours) return hours.error();
  b.hours = *hours;
  const auto bouts = j.find("bouts");
  if (bouts == j.end() || !bouts->is_array() || bouts->empty())
    return Error{"field 'bouts' is not a non-empty array of observations"};
  for (std::size_t k = 0; k < bouts->size(); ++k) {
    auto o = observationFromJson((*bouts)[k]);
    if (!o) return Error{"bouts[" + std::to_string(k) + "]: " + o.error().message};
    b.bouts.push_back(*o);
  }
  const auto top_up = j.find("top_up_targets");
  if (top_up != j.end()) {
    if (!top_up->is_array()) return Error{"field 'top_up_targets' is not an array"};
    for (std::size_t k = 0; k < top_up->size(); ++k) {
      const json holder{{"target", (*top_up)[k]}};
      auto t = getTarget(holder, "target");
      if (!t || *t == kFreePose)
        return badField("top_up_targets[" + std::to_string(k) + "]",
                        "a target 0.." + std::to_string(kTargetCount - 1), (*top_up)[k]);
      b.top_up_targets.push_back(*t);
    }
  }
  auto d = getNumber(j, "", "d_efficiency", NAN, false, 0.0, 1.5);
  if (!d) return d.error();
  b.d_efficiency = *d;
  const auto temp = j.find("temperature");
  if (temp != j.end() && !temp->is_null()) {
    if (!temp->is_object()) return Error{"field 'temperature' is not an object"};
    auto k = getVec3(*temp, "k_g_per_c");
    if (!k) return Error{"temperature: " + k.error().message};
    auto se = getVec3(*temp, "k_stderr_g_per_c");
    if (!se) return Error{"temperature: " + se.error().message};
    auto t0 = getNumber(*temp, "temperature.", "reference_c", NAN, true, -100.0, 200.0);
    if (!t0) return t0.error();
    b.has_temperature = true;
    b.k_g_per_c = *k;
    b.k_stderr_g_per_c = *se;
    b.reference_c = *t0;
  }
  return b;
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
              {"rate_hz", number(d.rate_hz)},
              {"noise_g", d.noise_g},
              {"pose_error_g", number(d.pose_error_g)}};
}

Result<SensorIdentity> sensorIdentityFromJson(const json& j) {
  if (!j.is_object()) return Error{"the device is not a JSON object"};
  SensorIdentity d;
  d.name = getString(j, "name");
  d.transport = getString(j, "transport");
  d.serial = getString(j, "serial");
  d.profile = getString(j, "profile");
  d.units = getString(j, "units");
  const std::string p = "device.";
  for (const char* key : {"vid", "pid"}) {
    if (!j.contains(key)) continue;  // older files
    auto id = getInteger(j, p, key, 0, 65535);
    if (!id) return id.error();
    (key[0] == 'v' ? d.vid : d.pid) = static_cast<std::uint16_t>(*id);
  }
  auto sens = getNumber(j, p, "sensitivity", NAN, true, 0.0, INFINITY, true);
  if (!sens) return sens.error();
  auto zero = getVec3(j, "zero");
  if (!zero) return Error{"device: " + zero.error().message};
  auto range = getNumber(j, p, "range_g", INFINITY, false, 0.0, INFINITY, true);
  if (!range) return range.error();
  auto rate = getNumber(j, p, "rate_hz", NAN, false, 0.0, INFINITY, true);
  if (!rate) return rate.error();
  auto noise = getNumber(j, p, "noise_g", 0.0, false, 0.0, 1.0);
  if (!noise) return noise.error();
  d.noise_g = *noise;
  auto pose_error = getNumber(j, p, "pose_error_g", NAN, false, 0.0, 0.1);  // older: none
  if (!pose_error) return pose_error.error();
  d.pose_error_g = *pose_error;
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
              {"rearm_turn_deg", o.rearm_turn_deg},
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
  const json empty = json::object();
  auto section = [&](const char* key) -> const json& {
    const auto it = j.find(key);
    return it != j.end() && it->is_object() ? *it : empty;
  };
  const json& s = section("stillness");
  const json& f = section("fit");
  const json& v = section("verdict");
  // Each number: present → read and range-checked; absent → the default (older files).
  constexpr double kInf = INFINITY;
  struct Field {
    const json& obj;
    const char* prefix;
    const char* key;
    double& into;
    double lo, hi;
    bool lo_open;
  };
  const Field fields[] = {
      {s, "settings.stillness.", "window_s", o.stillness.window_s, 0.0, 60.0, true},
      {s, "settings.stillness.", "max_sd_g", o.stillness.max_sd_g, 0.0, 1.0, true},
      {s, "settings.stillness.", "hold_s", o.stillness.hold_s, 0.0, 3600.0, true},
      {s, "settings.stillness.", "max_gap_s", o.stillness.max_gap_s, 0.0, 3600.0, true},
      {s, "settings.stillness.", "onset_trim_s", o.stillness.onset_trim_s, 0.0, 60.0, false},
      {j, "settings.", "target_tolerance_deg", o.target_tolerance_deg, 0.0, 180.0, true},
      // Older journals also hold "uncalibrated_tolerance_deg": before the fit, the direction is
      // now aimed (core/model/aim.hpp) and the one tolerance above applies; the key is ignored.
      {j, "settings.", "rearm_turn_deg", o.rearm_turn_deg, 0.0, 180.0, true},
      {f, "settings.fit.", "tolerance", o.fit.tolerance, 0.0, 1.0, true},
      {f, "settings.fit.", "fallback_sigma_g", o.fit.fallback_sigma_g, 0.0, 1.0, true},
      {f, "settings.fit.", "pose_model_error_g", o.fit.pose_model_error_g, 0.0, 0.1, false},
      {v, "settings.verdict.", "max_temperature_span_c", o.verdict.max_temperature_span_c, 0.0,
       kInf, false},
      {v, "settings.verdict.", "outlier_family_alpha", o.verdict.outliers.family_alpha, 0.0, 0.5,
       true},
      {v, "settings.verdict.", "outlier_prior_dof", o.verdict.outliers.prior_dof, 0.0, kInf, false},
      {v, "settings.verdict.", "min_d_efficiency", o.verdict.min_d_efficiency, 0.0, 1.0, false},
      {v, "settings.verdict.", "max_residual_rms_mg", o.verdict.max_residual_rms_mg, 0.0, kInf,
       true},
      {v, "settings.verdict.", "max_scale_stderr", o.verdict.max_scale_stderr, 0.0, kInf, true},
      {v, "settings.verdict.", "max_offset_stderr_g", o.verdict.max_offset_stderr_g, 0.0, kInf,
       true},
  };
  for (const Field& field : fields) {
    auto r = getNumber(field.obj, field.prefix, field.key, field.into, false, field.lo, field.hi,
                       field.lo_open);
    if (!r) return r.error();
    field.into = *r;
  }
  if (f.contains("max_iterations")) {
    auto n = getInteger(f, "settings.fit.", "max_iterations", 1, 1000000);
    if (!n) return n.error();
    o.fit.max_iterations = static_cast<int>(*n);
  }
  const std::string mode = getString(j, "mode");
  if (mode == "manual")
    o.mode = CaptureMode::kManual;
  else if (mode == "auto" || mode.empty())
    o.mode = CaptureMode::kAuto;
  else
    return Error{"field 'settings.mode' must be \"auto\" or \"manual\" (got \"" + mode + "\")"};
  const std::string method = getString(f, "method");
  if (!method.empty()) {
    const auto m = parseFitMethod(method);
    if (!m) return Error{"field 'settings.fit.method': unknown fit method '" + method + "'"};
    o.fit.method = *m;
  }
  if (v.contains("reject_outliers")) {
    if (!v["reject_outliers"].is_boolean()) {
      return badField("settings.verdict.reject_outliers", "true or false", v["reject_outliers"]);
    }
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
    case JournalEntry::Op::kBase:
      j = json{{"op", "base"}, {"base", toJson(entry.base)}};
      break;
    case JournalEntry::Op::kForgetBase:
      j = json{{"op", "forget_base"}};
      break;
  }
  return writeLine(j.dump() + "\n");
}

std::string JournalContents::damageSummary() const {
  if (damaged_lines == 0) return {};
  return std::to_string(damaged_lines) + " damaged line" + (damaged_lines == 1 ? "" : "s") +
         " skipped (the first, line " + std::to_string(first_damaged_line) + ": " + first_damage +
         "); every intact line before and after it was kept. If a lost line was an undo, a retake "
         "or a clear, check the poses";
}

namespace {

// Reads a session file; `intact` (when given) receives the text of every line kept, header
// first, each with its line end.
Result<JournalContents> readJournal(const std::string& path, std::vector<std::string>* intact) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"Could not open the session file " + path + ": " + systemError() + "."};
  // The cap: a session file of 12 poses is about 10 kB; one far larger is not a session.
  std::string text;
  {
    char buffer[1 << 16];
    while (in.read(buffer, sizeof buffer), in.gcount() > 0) {
      text.append(buffer, static_cast<std::size_t>(in.gcount()));
      if (text.size() > kMaxJournalBytes) {
        return Error{"The session file " + path + " is larger than " +
                     std::to_string(kMaxJournalBytes >> 20) +
                     " MiB, far more than any session (12 poses take about 10 kB): it is not "
                     "an icocal session file. It was not read or changed; move it away to "
                     "start a new session."};
      }
    }
  }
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
    if (!have_header) {
      if (j.is_discarded() || !j.is_object() || getString(j, "format") != kJournalFormat) {
        return Error{"The file " + path +
                     " is not an icocal session file (its first line has "
                     "no \"format\": \"icocal-session\")."};
      }
      const auto version = j.find("version");
      if (version == j.end() || !version->is_number_integer() || version->get<double>() < 1 ||
          version->get<double>() > kJournalVersion) {
        return Error{"The session file " + path + " is of version " +
                     (version == j.end() ? std::string("(none)") : shown(*version)) +
                     "; this icocal reads version " + std::to_string(kJournalVersion) +
                     " (a newer one needs a newer icocal)."};
      }
      auto device = sensorIdentityFromJson(j.value("device", json::object()));
      if (!device) return Error{where + " (the header): " + device.error().message};
      auto options = sessionOptionsFromJson(j.value("settings", json::object()));
      if (!options) return Error{where + " (the header): " + options.error().message};
      contents.device = std::move(*device);
      contents.options = *options;
      have_header = true;
      if (intact) intact->push_back(line + "\n");
      continue;
    }
    // Every later line is one self-contained change: a damaged one is skipped and counted,
    // and the lines after it still read.
    auto entry = [&]() -> Result<JournalEntry> {
      if (j.is_discarded() || !j.is_object()) return Error{"not a JSON object"};
      JournalEntry e;
      const std::string op = getString(j, "op");
      if (op == "capture") {
        auto o = observationFromJson(j.value("observation", json()));
        if (!o) return Error{"observation: " + o.error().message};
        e.op = JournalEntry::Op::kCapture;
        e.observation = *o;
      } else if (op == "undo") {
        e.op = JournalEntry::Op::kUndo;
      } else if (op == "retake") {
        e.op = JournalEntry::Op::kRetake;
        auto t = getTarget(j, "target");
        if (!t) return Error{"retake: " + t.error().message};
        e.target = *t;
      } else if (op == "clear") {
        e.op = JournalEntry::Op::kClear;
      } else if (op == "base") {
        auto b = recordingBaseFromJson(j.value("base", json()));
        if (!b) return Error{"base: " + b.error().message};
        e.op = JournalEntry::Op::kBase;
        e.base = std::move(*b);
      } else if (op == "forget_base") {
        e.op = JournalEntry::Op::kForgetBase;
      } else {
        return Error{"unknown operation '" + op + "'"};
      }
      return e;
    }();
    if (!entry) {
      if (contents.damaged_lines++ == 0) {
        contents.first_damaged_line = line_number;
        contents.first_damage = entry.error().message;
      }
      continue;
    }
    contents.entries.push_back(std::move(*entry));
    if (intact) intact->push_back(line + "\n");
  }
  if (!have_header) return Error{"The session file " + path + " is empty (no header line)."};
  return contents;
}

}  // namespace

Result<JournalContents> Journal::read(const std::string& path) {
  return readJournal(path, nullptr);
}

Result<std::string> Journal::setAsideDamaged(const std::string& path) {
  std::vector<std::string> intact;
  auto contents = readJournal(path, &intact);
  if (!contents) return contents.error();
  // The original stays, under a name of its own; a hard link, so it is never copied or lost.
  std::string kept;
  for (int n = 1;; ++n) {
    kept = path + ".damaged-" + std::to_string(n);
    if (::link(path.c_str(), kept.c_str()) == 0) break;
    if (errno != EEXIST || n >= 1000) {
      return Error{"Could not keep the damaged session file " + path + " as " + kept + ": " +
                   systemError() + "; it was not changed."};
    }
  }
  // The intact lines into a new file, made durable, then renamed over the damaged one.
  const std::string tmp = path + ".recovered.tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return Error{"Could not write the recovered session file " + tmp + ": " + systemError() +
                 "; the damaged file " + path + " was not changed."};
  }
  bool ok = true;
  for (const std::string& line : intact) {
    const char* p = line.data();
    std::size_t left = line.size();
    while (ok && left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0 && errno == EINTR) continue;
      ok = n > 0;
      if (ok) {
        p += n;
        left -= static_cast<std::size_t>(n);
      }
    }
  }
  ok = ok && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || ::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = systemError();
    ::unlink(tmp.c_str());
    return Error{"Could not write the recovered session file: " + why + "; the damaged file " +
                 path + " was not changed."};
  }
  syncParentDirectory(path);
  return kept;
}

}  // namespace icocal
