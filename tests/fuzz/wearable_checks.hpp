// What every wearable-file reader must hold on any input, checked by the fuzz targets: samples
// finite and in time order, one flagged sample per gap, counts consistent with what was
// delivered, a refusal with a message.
#pragma once

#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/files/format_reader.hpp"

namespace icocal::fuzz {

inline void drain(FormatReader& r) {
  std::vector<Sample> block;
  std::uint64_t samples = 0, flagged = 0;
  double last_t = -INFINITY;
  while (r.readBlock(block)) {
    if (block.empty()) std::abort();
    for (const Sample& s : block) {
      if (!s.finite() || !(s.t > last_t)) std::abort();
      last_t = s.t;
      if (s.afterGap()) ++flagged;
    }
    samples += block.size();
  }
  if (!block.empty()) std::abort();
  const ReadCounts& c = r.counts();
  if (c.samples != samples || flagged != c.gaps) std::abort();
  if (c.damaged.size() > ReadCounts::kKeptEntries || c.damaged.size() > c.damaged_blocks)
    std::abort();
  if (c.gap_list.size() > ReadCounts::kKeptEntries || c.gap_list.size() > c.gaps) std::abort();
  for (const DamagedBlock& d : c.damaged)
    if (d.reason.empty()) std::abort();
  for (const TimeGap& g : c.gap_list)
    if (!(g.t_end > g.t_start) || g.reason.empty()) std::abort();
  if (!r.info().axes_in_g || !r.info().unix_time) std::abort();
}

}  // namespace icocal::fuzz
