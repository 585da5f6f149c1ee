#include "ui/render/frame_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace icocal::ui {

double FrameStats::meanMs() const {
  if (frames_ms_.empty()) return 0.0;
  return std::accumulate(frames_ms_.begin(), frames_ms_.end(), 0.0) /
         static_cast<double>(frames_ms_.size());
}

double FrameStats::p95Ms() const {
  if (frames_ms_.empty()) return 0.0;
  std::vector<double> sorted = frames_ms_;
  std::sort(sorted.begin(), sorted.end());
  const auto rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

double FrameStats::maxMs() const {
  if (frames_ms_.empty()) return 0.0;
  return *std::max_element(frames_ms_.begin(), frames_ms_.end());
}

std::string FrameStats::summary() const {
  char text[160];
  std::snprintf(text, sizeof text, "frames %zu  mean %.2f ms  p95 %.2f ms  max %.2f ms", count(),
                meanMs(), p95Ms(), maxMs());
  return text;
}

}  // namespace icocal::ui
