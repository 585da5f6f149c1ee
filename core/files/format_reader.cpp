#include "core/files/format_reader.hpp"

#include <algorithm>
#include <cstring>

namespace icocal {

std::string_view toString(RecordingFormat f) {
  switch (f) {
    case RecordingFormat::kCsv:
      return "csv";
    case RecordingFormat::kCwa:
      return "cwa";
    case RecordingFormat::kGt3x:
      return "gt3x";
    case RecordingFormat::kGeneActivBin:
      return "geneactiv-bin";
  }
  return "csv";
}

RecordingFormat detectRecordingFormat(std::span<const unsigned char> b) {
  // .cwa: "MD" then packetLength 1020 (0x03FC, little-endian): the 1024-byte header.
  if (b.size() >= 4 && b[0] == 'M' && b[1] == 'D' && b[2] == 0xFC && b[3] == 0x03)
    return RecordingFormat::kCwa;
  // .gt3x: a ZIP archive, whose first local file header starts "PK\3\4".
  if (b.size() >= 4 && b[0] == 'P' && b[1] == 'K' && b[2] == 3 && b[3] == 4)
    return RecordingFormat::kGt3x;
  // GENEActiv .bin: ASCII, its first line "Device Identity".
  constexpr std::string_view kGeneActiv = "Device Identity";
  if (b.size() >= kGeneActiv.size() &&
      std::memcmp(b.data(), kGeneActiv.data(), kGeneActiv.size()) == 0)
    return RecordingFormat::kGeneActivBin;
  return RecordingFormat::kCsv;
}

void FormatReader::addDamaged(DamagedBlock block) {
  ++counts_.damaged_blocks;
  if (counts_.damaged.size() < ReadCounts::kKeptEntries)
    counts_.damaged.push_back(std::move(block));
}

void FormatReader::addGap(TimeGap gap) {
  ++counts_.gaps;
  if (counts_.gap_list.size() < ReadCounts::kKeptEntries)
    counts_.gap_list.push_back(std::move(gap));
}

void FormatReader::noteTemperature(float celsius) {
  if (std::isnan(celsius)) return;
  if (std::isnan(counts_.temperature_min) || celsius < counts_.temperature_min)
    counts_.temperature_min = celsius;
  if (std::isnan(counts_.temperature_max) || celsius > counts_.temperature_max)
    counts_.temperature_max = celsius;
}

}  // namespace icocal
