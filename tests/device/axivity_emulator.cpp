// The emulated AX3/AX6 (see axivity_emulator.hpp).
#include "axivity_emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

namespace icocal::testing {
namespace {

using Clock = std::chrono::steady_clock;

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
  return s;
}

}  // namespace

AxivityEmulator::AxivityEmulator(AxivityEmulatorOptions options) : options_(std::move(options)) {
  if (options_.serial.empty())
    options_.serial = (options_.ax6 ? "AX6" : "CWA") + options_.device_id;
  rate_code_ = options_.rate_code;
  metadata_ = options_.metadata;
  metadata_.resize(448, ' ');
  if (options_.adopt_master_fd >= 0) {
    master_ = options_.adopt_master_fd;
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    link_ = options_.adopt_port;
  } else {
    char templ[] = "/tmp/icocal-axivity-XXXXXX";
    dir_ = ::mkdtemp(templ) ? templ : "";
    link_ = dir_ + "/ttyACM0";
    openPty();
  }
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

AxivityEmulator::~AxivityEmulator() {
  thread_.request_stop();
  if (thread_.joinable()) thread_.join();
  closePty();
  std::error_code ec;
  if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
}

void AxivityEmulator::openPty() {
  if (options_.adopt_master_fd >= 0) return;
  std::lock_guard lock(mutex_);
  char name[256] = {};
  int master = -1, slave = -1;
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) return;
  termios raw{};
  ::tcgetattr(slave, &raw);
  ::cfmakeraw(&raw);
  ::tcsetattr(slave, TCSANOW, &raw);
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  master_ = master;
  slave_ = slave;
  pty_name_ = name;
  input_.clear();
  std::error_code ec;
  std::filesystem::remove(link_ + ".new", ec);
  std::filesystem::create_symlink(pty_name_, link_ + ".new", ec);
  std::filesystem::rename(link_ + ".new", link_, ec);
}

void AxivityEmulator::closePty() {
  if (options_.adopt_master_fd >= 0) return;
  std::lock_guard lock(mutex_);
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
  slave_ = master_ = -1;
  streaming_ = false;  // a device that leaves the bus ends its stream
}

void AxivityEmulator::unplug() {
  closePty();
}
void AxivityEmulator::replug() {
  openPty();
}

std::string AxivityEmulator::ptyName() const {
  std::lock_guard lock(mutex_);
  return pty_name_;
}

std::vector<std::string> AxivityEmulator::commands() const {
  std::lock_guard lock(mutex_);
  return commands_;
}

bool AxivityEmulator::received(const std::string& prefix) const {
  std::lock_guard lock(mutex_);
  const std::string p = upper(prefix);
  return std::any_of(commands_.begin(), commands_.end(),
                     [&](const std::string& c) { return upper(c).rfind(p, 0) == 0; });
}

int AxivityEmulator::rateCode() const {
  std::lock_guard lock(mutex_);
  return rate_code_;
}

std::string AxivityEmulator::metadata() const {
  std::lock_guard lock(mutex_);
  return metadata_;
}

void AxivityEmulator::setMetadata(std::string text) {
  std::lock_guard lock(mutex_);
  text.resize(448, ' ');
  metadata_ = std::move(text);
}

void AxivityEmulator::reply(const std::string& text) {
  const std::string line = text + "\r\n";
  std::size_t done = 0;
  for (int tries = 0; done < line.size() && tries < 200; ++tries) {
    const ssize_t n = ::write(master_, line.data() + done, line.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else {
      ::usleep(500);
    }
  }
}

void AxivityEmulator::handle(const std::string& line) {
  commands_.push_back(line);
  const std::string cmd = upper(line);
  char text[128];
  if (cmd == "ID") {
    reply(std::string("ID=") + (options_.ax6 ? "AX6" : "CWA") + ",17,45," + options_.device_id);
  } else if (cmd == "RATE" || cmd.rfind("RATE ", 0) == 0) {
    if (cmd.size() > 5) {
      const int code = std::atoi(cmd.c_str() + 5);
      const int f = code & 15;
      if (code < 0 || code > 255 || f < 6) {
        reply("ERROR: Invalid rate " + cmd.substr(5));
        return;
      }
      rate_code_ = code;
    }
    const double hz = 3200.0 / (1 << (15 - (rate_code_ & 15)));
    if (options_.ax6) {
      std::snprintf(text, sizeof text, "RATE=%d,%g,%d", rate_code_, hz, options_.gyro_range_dps);
    } else {
      std::snprintf(text, sizeof text, "RATE=%d,%g", rate_code_, hz);
    }
    reply(text);
  } else if (cmd == "TIME") {
    reply("TIME=2026-12-16,05:00:00");
  } else if (cmd == "SAMPLE 1") {
    reply("$BATT=718,4160,mV,98,1");
  } else if (cmd == "SAMPLE 3" && !std::isnan(options_.temperature_c)) {
    std::snprintf(text, sizeof text, "$TEMP=%d,%d,0.1dC",
                  int(std::lround((options_.temperature_c + 50.0) * 256.0 / 75.0)),
                  int(std::lround(options_.temperature_c * 10.0)));
    reply(text);
  } else if (cmd == "STREAM") {
    streaming_ = true;
  } else if (cmd.rfind("ANNOTATE", 0) == 0 && cmd.size() >= 10 && std::isdigit(cmd[8]) &&
             std::isdigit(cmd[9])) {
    const int id = (cmd[8] - '0') * 10 + (cmd[9] - '0');
    if (id > 13) {
      reply("ERROR: Invalid annotation id " + std::to_string(id));
      return;
    }
    if (cmd.size() > 10 && cmd[10] == '=') {
      std::string value = line.substr(11, 32);
      value.resize(32, ' ');
      metadata_.replace(static_cast<std::size_t>(id) * 32, 32, value);
    }
    std::snprintf(text, sizeof text, "ANNOTATE%02d=", id);
    reply(text + metadata_.substr(static_cast<std::size_t>(id) * 32, 32));
  } else if (cmd == "COMMIT" || cmd.rfind("FORMAT", 0) == 0) {
    reply("COMMIT");  // what the device answers; the tests check it was never asked
  } else {
    reply("ERROR: Unknown command: " + line);
  }
}

void AxivityEmulator::run(std::stop_token stop) {
  std::mt19937_64 rng(options_.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> interval(1.0 / options_.max_rate_hz,
                                                  1.0 / options_.min_rate_hz);
  TourOptions tour_options = options_.tour;
  tour_options.rate_hz = 1000.0;  // the path, evaluated finely; lines sample it in wall time
  SimulatedSensor sensor;
  sensor.truth = options_.truth;
  SimulatedTour tour(sensor, tour_options);
  Sample scratch;
  bool tour_started = false, tour_over = false;
  Clock::time_point tour_t0{}, next_line = Clock::now(), last_line{};
  Vec3 ar = Vec3::Zero(), pose_bias = Vec3::Zero();
  int last_target = -2;
  Eigen::Quaterniond last_q = Eigen::Quaterniond::Identity();
  const double cpg = options_.ax6 ? 4096.0 : 256.0;

  while (!stop.stop_requested()) {
    std::unique_lock lock(mutex_);
    if (master_ < 0) {
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    pollfd p{master_, POLLIN, 0};
    const int ready = ::poll(&p, 1, 1);
    if (ready > 0 && (p.revents & POLLIN) == 0 && (p.revents & POLLHUP)) {
      // No program has the port open (a pty's master hangs up then): wait for one.
      streaming_ = false;
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    if (ready > 0 && (p.revents & POLLIN)) {
      char buffer[512];
      const ssize_t n = ::read(master_, buffer, sizeof buffer);
      if (n > 0) input_.append(buffer, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = input_.find('\n')) != std::string::npos) {
        std::string line = input_.substr(0, nl);
        input_.erase(0, nl + 1);
        while (!line.empty() && (line.back() == '\r')) line.pop_back();
        while (!line.empty() && line.front() == '\r') line.erase(0, 1);
        if (streaming_) {
          streaming_ = false;  // any line sent ends the preview stream
          if (line.empty()) continue;
        }
        if (!line.empty()) handle(line);
      }
    }
    const auto now = Clock::now();
    if (!streaming_) {
      next_line = now;
      continue;
    }
    if (now < next_line) continue;
    next_line = now + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>(interval(rng)));
    if (!tour_started) {
      tour_started = true;
      tour_t0 = now;
      last_line = now;
    }
    const double t = std::chrono::duration<double>(now - tour_t0).count();
    while (!tour_over && tour.time() < t) {
      if (!tour.next(scratch)) tour_over = true;
    }
    if (tour_over) tour_done_ = true;
    std::array<int, 6> counts{};
    if (options_.fixed_counts) {
      counts = *options_.fixed_counts;
    } else {
      if (tour.currentTarget() != last_target) {
        last_target = tour.currentTarget();
        for (int i = 0; i < 3; ++i) pose_bias(i) = options_.pose_error_g * normal(rng);
      }
      for (int i = 0; i < 3; ++i) {
        ar(i) = 0.9 * ar(i) + std::sqrt(1 - 0.81) * options_.correlated_noise_g * normal(rng);
      }
      Vec3 v = sensor.idealReading(tour.gravityBody()) + pose_bias + ar;
      const int range = 16 >> ((rate_code_ >> 6) & 3);
      for (int i = 0; i < 3; ++i) {
        const double c = std::round((v(i) + options_.white_noise_g * normal(rng)) * cpg);
        counts[static_cast<std::size_t>(i)] =
            static_cast<int>(std::clamp(c, -range * cpg, range * cpg - 1));
      }
      const double dt = std::max(1e-3, std::chrono::duration<double>(now - last_line).count());
      const Eigen::AngleAxisd rel(last_q.inverse() * tour.orientation());
      const Vec3 dps = rel.axis() * rel.angle() * (180.0 / M_PI) / dt;
      for (int i = 0; i < 3; ++i) {
        counts[static_cast<std::size_t>(3 + i)] =
            static_cast<int>(std::lround(dps(i) * 32768.0 / options_.gyro_range_dps));
      }
      last_q = tour.orientation();
    }
    last_line = now;
    char text[96];
    if (options_.ax6) {
      std::snprintf(text, sizeof text, "%d,%d,%d,%d,%d,%d", counts[0], counts[1], counts[2],
                    counts[3], counts[4], counts[5]);
    } else {
      std::snprintf(text, sizeof text, "%d,%d,%d", counts[0], counts[1], counts[2]);
    }
    reply(text);
    ++lines_;
  }
}

}  // namespace icocal::testing
