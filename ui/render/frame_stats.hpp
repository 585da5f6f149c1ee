// Frame-time statistics for --bench-frames: mean, 95th percentile and maximum (ms).
#pragma once

#include <string>
#include <vector>

namespace icocal::ui {

/// Collected frame times.
class FrameStats {
 public:
  /// Adds one frame's duration in milliseconds.
  void add(double ms) { frames_ms_.push_back(ms); }
  std::size_t count() const { return frames_ms_.size(); }
  double meanMs() const;
  /// Nearest-rank 95th percentile.
  double p95Ms() const;
  double maxMs() const;
  /// "frames 600  mean 7.1 ms  p95 9.8 ms  max 14.2 ms".
  std::string summary() const;

 private:
  std::vector<double> frames_ms_;
};

}  // namespace icocal::ui
