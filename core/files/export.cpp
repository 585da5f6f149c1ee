#include "core/files/export.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cassert>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <mutex>
#include <thread>

#include "core/capture/durable.hpp"
#include "core/capture/saturation.hpp"
#include "core/files/axivity_key.hpp"
#include "core/model/number_text.hpp"

namespace icocal {
namespace {

// A float literal: the nearest float, 9 significant digits, always with a '.' or exponent.
// Numbers go through std::to_chars (number_text.hpp), never printf: a header written under a
// locale with a decimal comma would not compile.
std::string floatLiteral(double v) {
  std::string s = generalText(double(static_cast<float>(v)), 9);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s + "f";
}

// Device strings are untrusted: keep printable ASCII, and never close the comment.
std::string commentSafe(const std::string& s) {
  std::string out;
  for (char c : s) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  for (std::size_t at; (at = out.find("*/")) != std::string::npos;) out.replace(at, 2, "*_/");
  return out;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return out;
}

std::string hex4(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", v & 0xffffu);
  return buf;
}

// A device string on one line, for a CSV comment.
std::string oneLine(const std::string& s) {
  std::string out;
  for (char c : s) out += (c == '\n' || c == '\r') ? ' ' : c;
  return out;
}

}  // namespace

bool isValidCPrefix(std::string_view p) {
  if (p.empty() || p.size() > 32 || (p[0] >= '0' && p[0] <= '9')) return false;
  for (char c : p)
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

std::string calibrationCHeader(const CalibrationFile& f, std::string_view prefix_view) {
  assert(isValidCPrefix(prefix_view));
  const std::string P(prefix_view);
  const std::string fn = lower(prefix_view) + "_apply";
  const SensorIdentity& id = f.sensor;
  const FitResult& fit = f.fit;
  std::string h;
  h += "/* Accelerometer calibration written by icocal " + commentSafe(f.software_version) +
       ". Do not edit: regenerate with `icocal export`.\n";
  h += " *\n";
  h += " * Device:        " + commentSafe(id.name) + "\n";
  h += " * Transport:     " + commentSafe(id.transport) + ", VID:PID " + hex4(id.vid) + ":" +
       hex4(id.pid) + ", serial " + (id.serial.empty() ? "(none)" : commentSafe(id.serial)) +
       ", profile " + (id.profile.empty() ? "(none)" : commentSafe(id.profile)) + "\n";
  h += " * Calibrated:    " + commentSafe(f.created) + " (UTC), " +
       std::to_string(f.observations.size()) + " poses, " + std::string(toString(fit.method)) +
       " fit\n";
  h += " * D-efficiency:  " + fixedText(fit.design.d_efficiency, 4) +
       "   G-efficiency: " + fixedText(fit.design.g_efficiency, 4) + "\n";
  h += " * Error of |a| - 1 g: " + fixedText(fit.error_before_mg, 2) + " mg before, " +
       fixedText(fit.error_after_mg, 2) + " mg after (mean absolute)\n";
  h += " *\n";
  const bool with_k = f.temperature.has_value();
  if (with_k) {
    h += " * Model (Ye & Su 2015, eq. 8, with a temperature term): a = S (v + O + K (t - T0)),\n";
    h += " * v = (raw - ZERO) / SENSITIVITY_PER_G, t the sensor's temperature in degC,\n";
  } else {
    h += " * Model (Ye & Su 2015, eq. 8): a = S (v + O), v = (raw - ZERO) / SENSITIVITY_PER_G,\n";
  }
  h += " * raw in " + commentSafe(id.units) + ", v and a in g, S symmetric and dimensionless.\n";
  if (with_k)
    h += " * " + fn +
         "() takes the temperature: this calibration is wrong without it (K in g/degC).\n";
  h += " */\n";
  const std::string guard = P + "_CALIBRATION_H";
  h += "#ifndef " + guard + "\n#define " + guard + "\n\n";
  h += "#define " + P + "_SENSITIVITY_PER_G " + floatLiteral(id.input.sensitivity) + "\n\n";
  h += "static const float " + P + "_ZERO[3] = {" + floatLiteral(id.input.zero(0)) + ", " +
       floatLiteral(id.input.zero(1)) + ", " + floatLiteral(id.input.zero(2)) + "};\n";
  h += "static const float " + P + "_S[3][3] = {\n";
  for (int r = 0; r < 3; ++r) {
    h += "    {" + floatLiteral(fit.calibration.S(r, 0)) + ", " +
         floatLiteral(fit.calibration.S(r, 1)) + ", " + floatLiteral(fit.calibration.S(r, 2)) +
         (r < 2 ? "},\n" : "}};\n");
  }
  h += "static const float " + P + "_O[3] = {" + floatLiteral(fit.calibration.O(0)) + ", " +
       floatLiteral(fit.calibration.O(1)) + ", " + floatLiteral(fit.calibration.O(2)) +
       "}; /* g */\n";
  if (with_k) {
    const Vec3& k = f.temperature->coefficients_g_per_c;
    h += "static const float " + P + "_K[3] = {" + floatLiteral(k(0)) + ", " + floatLiteral(k(1)) +
         ", " + floatLiteral(k(2)) + "}; /* g/degC */\n";
    h += "#define " + P + "_T0_C " + floatLiteral(f.temperature->reference_c) + "\n";
  }
  h += "\n";
  if (with_k) {
    h += "/* a_g = S ((raw - ZERO) / SENSITIVITY_PER_G + O + K (temperature_c - T0)) */\n";
    h += "static inline void " + fn + "(const float raw[3], float temperature_c, float a_g[3]) {\n";
  } else {
    h += "/* a_g = S ((raw - ZERO) / SENSITIVITY_PER_G + O) */\n";
    h += "static inline void " + fn + "(const float raw[3], float a_g[3]) {\n";
  }
  h += "  float v[3];\n";
  h += "  int i;\n";
  h += "  for (i = 0; i < 3; ++i) v[i] = (raw[i] - " + P + "_ZERO[i]) / " + P +
       "_SENSITIVITY_PER_G + " + P + "_O[i]" +
       (with_k ? " + " + P + "_K[i] * (temperature_c - " + P + "_T0_C)" : std::string()) + ";\n";
  h += "  for (i = 0; i < 3; ++i) a_g[i] = " + P + "_S[i][0] * v[0] + " + P + "_S[i][1] * v[1] + " +
       P + "_S[i][2] * v[2];\n";
  h += "}\n\n";
  h += "#endif /* " + guard + " */\n";
  return h;
}

std::string observationsCsv(const CalibrationFile& f) {
  std::string out;
  out += "# icocal observations of " + oneLine(f.sensor.name) + " (serial " +
         oneLine(f.sensor.serial) + "), calibrated " + oneLine(f.created) + "\n";
  out +=
      "# x,y,z: mean uncalibrated acceleration V (g); cov_*: covariance of the mean (g^2); "
      "t in s; temperature in degC (empty: unknown); residual_mg: " +
      std::string(f.temperature ? "|S(V+O+K(T-T0))| - 1 g" : "|S(V+O)| - 1 g") + " in mg\n";
  out +=
      "target,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,samples,t_start,t_end,"
      "temperature,residual_mg\n";
  // Shortest decimal forms that read back to the same doubles.
  const auto put = [&out](double v, char after) {
    char buf[32];
    out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
    out += after;
  };
  for (const Observation& o : f.observations) {
    const Mat3& c = o.covariance;
    out += std::to_string(o.target) + ',';
    for (double v :
         {o.mean(0), o.mean(1), o.mean(2), c(0, 0), c(0, 1), c(0, 2), c(1, 1), c(1, 2), c(2, 2)})
      put(v, ',');
    out += std::to_string(o.samples) + ',';
    put(o.t_start, ',');
    put(o.t_end, ',');
    if (!std::isnan(o.temperature))
      put(o.temperature, ',');
    else
      out += ',';
    put((f.calibratedFromG(o.mean, o.temperature).norm() - 1.0) * 1000.0, '\n');
  }
  return out;
}

namespace {

// Output buffer of applyCalibrationToRecording, flushed to a file descriptor.
class OutputBuffer {
 public:
  static constexpr std::size_t kBytes = std::size_t{1} << 20;
  static constexpr std::size_t kRowMax = 256;  ///< room one row can need

  explicit OutputBuffer(int fd) : fd_(fd), data_(kBytes) {}

  char* cursor() { return data_.data() + used_; }
  void advance(char* p) { used_ = std::size_t(p - data_.data()); }
  bool nearlyFull() const { return used_ + kRowMax > kBytes; }
  std::uint64_t written() const { return written_; }

  // Writes the buffer out; false on a write error (errno set).
  bool flush() {
    std::size_t done = 0;
    while (done < used_) {
      const ssize_t n = ::write(fd_, data_.data() + done, used_ - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      done += std::size_t(n);
    }
    written_ += used_;
    used_ = 0;
    return true;
  }

 private:
  int fd_;
  std::vector<char> data_;
  std::size_t used_ = 0;
  std::uint64_t written_ = 0;
};

char* putShortest(char* p, double v) {
  return std::to_chars(p, p + 32, v).ptr;
}
char* putShortest(char* p, float v) {
  return std::to_chars(p, p + 32, v).ptr;
}
// Fixed point with 9 decimals ("%.9f"): a few times faster than printf-style formatting. Values
// of 9e9 or more (never an acceleration in g) fall back to 9 significant digits.
char* putFixed9(char* p, double v) {
  if (!(std::abs(v) < 9.0e9)) return std::to_chars(p, p + 32, v, std::chars_format::general, 9).ptr;
  const double scaled = v * 1e9;
  long long n = static_cast<long long>(scaled < 0 ? scaled - 0.5 : scaled + 0.5);
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  auto u = static_cast<unsigned long long>(n);
  p = std::to_chars(p, p + 24, u / 1000000000ull).ptr;
  *p++ = '.';
  // Nine fraction digits, two at a time (32-bit divisions by constants are multiplications).
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  auto fraction = static_cast<std::uint32_t>(u % 1000000000ull);
  for (int i = 7; i >= 1; i -= 2) {
    const std::uint32_t pair = fraction % 100;
    fraction /= 100;
    p[i] = kPairs[2 * pair];
    p[i + 1] = kPairs[2 * pair + 1];
  }
  p[0] = char('0' + fraction);
  return p + 9;
}

}  // namespace

namespace {

// n / 10^decimals in decimal, trailing zeros of the fraction (and a bare '.') left out.
char* putScaledTrimmed(char* p, long long n, int decimals, unsigned long long power) {
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  const auto u = static_cast<unsigned long long>(n);
  p = std::to_chars(p, p + 24, u / power).ptr;
  auto fraction = u % power;
  if (fraction == 0) return p;
  while (fraction % 10 == 0) {
    fraction /= 10;
    --decimals;
  }
  *p = '.';
  for (int i = decimals; i >= 1; --i) {
    p[i] = char('0' + fraction % 10);
    fraction /= 10;
  }
  return p + decimals + 1;
}

// A time in the shortest form that reads back to the same double. Sample clocks have at most 6
// decimals: then n / 10^6 (exact division, correctly rounded) equals v, so the decimal n·10⁻⁶,
// which parses to the same correctly rounded double, is the one decimal of ≤ 6 places that does
// (below 4e9 their spacing is wider than an ulp), trimmed it is the shortest. Others:
// std::to_chars.
char* putTime(char* p, double v) {
  if (std::abs(v) < 4.0e9) {
    const long long n = std::llround(v * 1e6);
    if (double(n) / 1e6 == v) return putScaledTrimmed(p, n, 6, 1000000ull);
  }
  return putShortest(p, v);
}

// A temperature in the shortest form that reads back to the same float (the same argument with
// 3 decimals and floats below 16000).
char* putTemperature(char* p, float v) {
  if (std::abs(v) < 16000.0f) {
    const long n = std::lround(v * 1000.0f);
    if (float(n) / 1000.0f == v) return putScaledTrimmed(p, n, 3, 1000ull);
  }
  return putShortest(p, v);
}

// Fixed point with 6 decimals (µs of a time in s); beyond 9e12 the shortest form.
char* putFixed6(char* p, double v) {
  if (!(std::abs(v) < 9.0e12)) return std::to_chars(p, p + 32, v).ptr;
  const double scaled = v * 1e6;
  long long n = static_cast<long long>(scaled < 0 ? scaled - 0.5 : scaled + 0.5);
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  const auto u = static_cast<unsigned long long>(n);
  p = std::to_chars(p, p + 24, u / 1000000ull).ptr;
  *p++ = '.';
  auto fraction = static_cast<std::uint32_t>(u % 1000000ull);
  for (int i = 5; i >= 0; --i) {
    p[i] = char('0' + fraction % 10);
    fraction /= 10;
  }
  return p + 6;
}

// A block of samples handed from the reading thread to the writing one.
struct SampleBlock {
  std::vector<Sample> samples;
  std::vector<std::size_t> lines;  // CSV line of each sample; empty for other formats
  std::uint64_t bytes_read = 0;    // of the input, after this block
};

// Two-slot hand-over between a reading thread and the writing one: the reader fills one block
// while the writer converts the other.
class BlockQueue {
 public:
  static constexpr std::size_t kSlots = 4;

  // Reader side: an empty block to fill, or nullptr when the writer stopped.
  SampleBlock* takeEmpty() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return stopped_ || !empty_.empty(); });
    if (stopped_) return nullptr;
    SampleBlock* b = empty_.back();
    empty_.pop_back();
    return b;
  }
  // Reader side: a filled block, or nullptr at the end of the input.
  void putFull(SampleBlock* b) {
    {
      std::lock_guard lock(mutex_);
      if (b == nullptr) {
        ended_ = true;
      } else {
        full_.push_back(b);
      }
    }
    changed_.notify_all();
  }
  // Writer side: the next filled block, or nullptr at the end.
  SampleBlock* takeFull() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return !full_.empty() || ended_; });
    if (full_.empty()) return nullptr;
    SampleBlock* b = full_.front();
    full_.erase(full_.begin());
    return b;
  }
  void putEmpty(SampleBlock* b) {
    {
      std::lock_guard lock(mutex_);
      empty_.push_back(b);
    }
    changed_.notify_all();
  }
  // Writer side: stop the reader (a write error).
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stopped_ = true;
    }
    changed_.notify_all();
  }
  BlockQueue() {
    for (auto& b : blocks_) empty_.push_back(&b);
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::array<SampleBlock, kSlots> blocks_;
  std::vector<SampleBlock*> empty_, full_;
  bool ended_ = false, stopped_ = false;
};

double threadCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Reads the input's next block into b; false at its end.
bool readInto(RecordingReader& input, SampleBlock& b) {
  if (!input.nextBlock(b.samples)) return false;
  b.lines.clear();
  if (const CsvReader* csv = input.csv())
    b.lines.assign(csv->blockLines().end() - std::ptrdiff_t(b.samples.size()),
                   csv->blockLines().end());
  b.bytes_read = input.bytesRead();
  return true;
}

}  // namespace

Result<ApplySummary> writeRecordingCsv(RecordingReader& input, const std::string& output_path,
                                       const RecordingCsvOptions& options) {
  const bool to_stdout = output_path == "-";
  const std::string tmp = output_path + ".tmp." + std::to_string(::getpid());
  const int fd = to_stdout ? STDOUT_FILENO
                           : ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{"cannot write " + tmp + ": " + std::strerror(errno)};
  const auto fail = [&](std::string message) -> Result<ApplySummary> {
    if (!to_stdout) {
      ::close(fd);
      ::unlink(tmp.c_str());
    }
    return Error{std::move(message)};
  };

  OutputBuffer out(fd);
  const bool with_temperature = options.always_temperature || input.info().has_temperature;
  {
    const std::string_view header = with_temperature ? "t,x,y,z,temperature\n" : "t,x,y,z\n";
    char* p = out.cursor();
    std::memcpy(p, header.data(), header.size());
    out.advance(p + header.size());
  }
  const InputUnits& units = options.calibration ? options.calibration->sensor.input : options.units;
  const Calibration* calibration =
      options.calibration ? &options.calibration->fit.calibration : nullptr;
  // The temperature term A = S (V + O + K (T − T0)), when the file has one.
  const TemperatureTerm* term = options.calibration && options.calibration->temperature
                                    ? &*options.calibration->temperature
                                    : nullptr;
  const double given_temperature = options.use.temperature_c;
  std::string refusal;  // set when a sample cannot be calibrated; stops the run
  const double inverse_sensitivity = 1.0 / units.sensitivity;
  const bool micro = options.time_microseconds;
  ApplySummary summary;
  const std::uint64_t total_in = input.totalBytes();

  // Converts and writes one block; false on a write error.
  const auto writeBlock = [&](const SampleBlock& b) {
    for (std::size_t k = 0; k < b.samples.size(); ++k) {
      const Sample& s = b.samples[k];
      const Vec3 v = (Vec3(s.axes[0], s.axes[1], s.axes[2]) - units.zero) * inverse_sensitivity;
      Vec3 a;
      if (term) {
        double t = s.temperature;
        if (s.hasTemperature()) {
          ++summary.temperature_own;
        } else if (!std::isnan(given_temperature)) {
          t = given_temperature;
          ++summary.temperature_given;
        } else {
          const std::size_t line = b.lines.empty() ? summary.samples + 1 : b.lines[k];
          refusal = (b.lines.empty() ? "sample " : "line ") + std::to_string(line) + " of " +
                    input.path() +
                    " has no temperature, and the calibration's temperature term needs one: "
                    "give --temperature C to use for samples without one";
          return false;
        }
        a = calibration->S *
            (v + calibration->O + term->coefficients_g_per_c * (t - term->reference_c));
      } else {
        a = calibration ? calibration->apply(v) : v;
      }
      if (s.saturated() || readingSaturated(s, units)) {
        if (summary.saturated++ == 0)
          summary.first_saturated_line = b.lines.empty() ? summary.samples + 1 : b.lines[k];
      }
      char* p = out.cursor();
      p = micro ? putFixed6(p, s.t) : putTime(p, s.t);
      *p++ = ',';
      p = putFixed9(p, a(0));
      *p++ = ',';
      p = putFixed9(p, a(1));
      *p++ = ',';
      p = putFixed9(p, a(2));
      if (with_temperature) {
        *p++ = ',';
        if (s.hasTemperature()) p = putTemperature(p, s.temperature);
      }
      *p++ = '\n';
      out.advance(p);
      ++summary.samples;
      if (out.nearlyFull()) {
        if (!out.flush()) return false;
        if (options.progress) options.progress(b.bytes_read, total_in, out.written());
      }
    }
    return true;
  };

  bool write_failed = false;
  const double cpu_start = threadCpuSeconds();
  if (options.read_ahead) {
    BlockQueue queue;
    std::thread reader([&] {
      const double reader_start = threadCpuSeconds();
      for (;;) {
        SampleBlock* b = queue.takeEmpty();
        if (b == nullptr) break;
        if (!readInto(input, *b)) {
          queue.putEmpty(b);
          break;
        }
        queue.putFull(b);
      }
      queue.putFull(nullptr);
      summary.read_cpu_s = threadCpuSeconds() - reader_start;
    });
    while (SampleBlock* b = queue.takeFull()) {
      if (!write_failed && !writeBlock(*b)) {
        write_failed = true;
        queue.stop();
      }
      queue.putEmpty(b);
    }
    reader.join();
  } else {
    SampleBlock b;
    while (!write_failed && readInto(input, b)) write_failed = !writeBlock(b);
  }
  summary.write_cpu_s = threadCpuSeconds() - cpu_start;
  if (!refusal.empty()) return fail(refusal);
  if (write_failed || !out.flush())
    return fail("cannot write " + (to_stdout ? std::string("standard output") : tmp) + ": " +
                std::strerror(errno));
  if (input.readError()) return fail(input.readError()->message);
  if (options.progress) options.progress(input.bytesRead(), total_in, out.written());
  if (!to_stdout) {
    // On disk before it takes the output's name: a crash then leaves the old file or the whole
    // new one, never a truncated one under the new name.
    if (::fdatasync(fd) != 0 || ::close(fd) != 0) {
      const std::string why = std::strerror(errno);
      ::unlink(tmp.c_str());
      return Error{"cannot write " + tmp + ": " + why};
    }
    if (std::rename(tmp.c_str(), output_path.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      ::unlink(tmp.c_str());
      return Error{"cannot rename " + tmp + " to " + output_path + ": " + why};
    }
    syncParentDirectory(output_path);
  }
  summary.malformed = input.malformedCount();
  summary.malformed_rows = input.malformedRows();
  summary.last_line_unterminated = input.lastLineUnterminated();
  summary.bytes_in = input.bytesRead();
  summary.bytes_out = out.written();
  return summary;
}

namespace {

// Locale-free (number_text.hpp), as every other number icocal writes.
std::string temperatureTermText(const TemperatureTerm& t) {
  return "K = (" + fixedText(1000 * t.coefficients_g_per_c(0), 3) + ", " +
         fixedText(1000 * t.coefficients_g_per_c(1), 3) + ", " +
         fixedText(1000 * t.coefficients_g_per_c(2), 3) +
         ") mg/°C about T0 = " + fixedText(t.reference_c, 2) + " °C";
}

}  // namespace

Status calibrationFitsInput(const CalibrationFile& cal, const RecordingReader& input,
                            const CalibrationUse& use) {
  if (cal.failed && !use.allow_failed) {
    std::string why;
    for (const std::string& r : cal.failed_reasons) why += (why.empty() ? "" : "; ") + r;
    return Error{"the calibration is marked failed (" + (why.empty() ? "no reason given" : why) +
                 "): it was written only because it was forced, and its numbers are not to be "
                 "trusted; calibrate again (a longer recording, or desk poses), or give "
                 "--allow-failed to use it anyway"};
  }
  if (input.info().axes_in_g && cal.sensor.input.sensitivity != 1.0)
    return Error{input.path() + " gives its axes in g, but the calibration " +
                 "expects raw units (" + generalText(cal.sensor.input.sensitivity, 6) +
                 " per g): calibrate from a recording in g (e.g. this file) and apply that"};
  if (cal.temperature && !input.info().has_temperature && std::isnan(use.temperature_c))
    return Error{"the calibration has a temperature term (" +
                 temperatureTermText(*cal.temperature) + "), but " + input.path() +
                 " has no temperature: give --temperature C, the temperature (°C) the recording "
                 "was made at, or apply a calibration without a temperature term"};
  return Ok{};
}

Result<ApplySummary> applyCalibrationToRecording(const CalibrationFile& cal, RecordingReader& input,
                                                 const std::string& output_path,
                                                 const ApplyProgress& progress,
                                                 const CalibrationUse& use) {
  if (auto fits = calibrationFitsInput(cal, input, use); !fits) return fits.error();
  RecordingCsvOptions options;
  options.calibration = &cal;
  options.progress = progress;
  options.use = use;
  return writeRecordingCsv(input, output_path, options);
}

std::string describeTemperatureTerm(const CalibrationFile& cal, const ApplySummary& s,
                                    const CalibrationUse& use) {
  if (!cal.temperature) return "";
  std::string text = "temperature term " + temperatureTermText(*cal.temperature) + " applied: ";
  const auto samples = [](std::size_t n) {
    return std::to_string(n) + (n == 1 ? " sample" : " samples");
  };
  if (s.temperature_own) text += samples(s.temperature_own) + " at their own temperature";
  if (s.temperature_given)
    text += std::string(s.temperature_own ? ", " : "") + samples(s.temperature_given) +
            " without one at " + generalText(use.temperature_c, 6) + " °C (--temperature)";
  if (!s.temperature_own && !s.temperature_given) text += "no samples";
  return text;
}

Result<CalibrationFile> calibrationFromRecording(const RecordingReader& input) {
  auto key = findIcocalKey(input.info().metadata);
  if (!key) return Error{input.path() + ": --cal auto: " + key.error().message};
  CalibrationFile f;
  f.sensor.name = input.info().device.empty() ? "recording " + input.path() : input.info().device;
  f.sensor.transport = "recording";
  f.sensor.serial = input.info().serial;
  f.sensor.units = "g";
  f.sensor.input.sensitivity = 1.0;
  f.sensor.rate_hz = std::isfinite(input.info().rate_hz) ? input.info().rate_hz : 0.0;
  const std::string& d = key->date;
  f.created = d.substr(0, 4) + "-" + d.substr(4, 2) + "-" + d.substr(6, 2) + "T00:00:00Z";
  f.software_version = "(the recording's _icocal key)";
  f.fit.calibration = key->calibration;
  f.fit.model = key->model;
  f.sources.push_back(CalibrationSource{"device key", input.path(), 0, 0.0});
  return f;
}

Result<std::string> icocalKeyValueFor(const CalibrationFile& cal, std::string_view name) {
  const std::string n(name);
  if (cal.failed)
    return Error{n +
                 " is marked failed (written by autocal --force); its numbers are not to be "
                 "trusted, so it is not put in a device's key"};
  if (cal.temperature)
    return Error{n + " has a temperature term (" + temperatureTermText(*cal.temperature) +
                 "), which the _icocal key (S and O only) cannot carry: a recording calibrated "
                 "from the key would be off by K (T − T0); apply the file itself with icocal "
                 "apply --cal FILE, or use a desk calibration"};
  std::string date;
  for (const char ch : cal.created) {
    if (ch >= '0' && ch <= '9') date += ch;
    if (date.size() == 8) break;
  }
  if (date.size() != 8) return Error{n + ": its 'created' time '" + cal.created + "' has no date"};
  return encodeIcocalKeyValue(cal.calibration(), date);
}

}  // namespace icocal
