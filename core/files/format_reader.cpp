#include "core/files/format_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/files/cwa_reader.hpp"
#include "core/files/geneactiv_reader.hpp"
#include "core/files/gt3x_reader.hpp"
#include "core/files/recording.hpp"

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

std::string_view toString(TimeUnit u) {
  switch (u) {
    case TimeUnit::kAuto:
      return "auto";
    case TimeUnit::kSeconds:
      return "s";
    case TimeUnit::kMilliseconds:
      return "ms";
    case TimeUnit::kMicroseconds:
      return "us";
    case TimeUnit::kNanoseconds:
      return "ns";
  }
  return "s";
}

std::optional<TimeUnit> parseTimeUnit(std::string_view text) {
  if (text == "auto") return TimeUnit::kAuto;
  if (text == "s" || text == "sec" || text == "seconds") return TimeUnit::kSeconds;
  if (text == "ms" || text == "milliseconds") return TimeUnit::kMilliseconds;
  if (text == "us" || text == "\xC2\xB5s" || text == "\xCE\xBCs" || text == "microseconds")
    return TimeUnit::kMicroseconds;
  if (text == "ns" || text == "nanoseconds") return TimeUnit::kNanoseconds;
  return std::nullopt;
}

Result<std::unique_ptr<FormatReader>> openFormatReader(const std::string& path,
                                                       const ReaderOptions& options) {
  RecordingFormat format = RecordingFormat::kCsv;
  if (path != "-") {
    // The first bytes decide; the reader then opens the file itself.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return Error{"cannot open recording " + path + ": " + std::strerror(errno)};
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
      ::close(fd);
      return Error{path + " is a directory, not a recording"};
    }
    unsigned char first[64];
    std::size_t got = 0;
    while (got < sizeof first) {
      const ssize_t n = ::read(fd, first + got, sizeof first - got);
      if (n > 0) {
        got += std::size_t(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const int err = errno;
        ::close(fd);
        return Error{"cannot read recording " + path + ": " + std::strerror(err)};
      }
      break;
    }
    ::close(fd);
    format = detectRecordingFormat(std::span<const unsigned char>(first, got));
  }
  switch (format) {
    case RecordingFormat::kCsv: {
      auto csv = CsvReader::open(path, options);
      if (!csv) return csv.error();
      return std::unique_ptr<FormatReader>(std::move(csv).value());
    }
    case RecordingFormat::kCwa: {
      auto cwa = CwaReader::open(path, options);
      if (!cwa) return cwa.error();
      return std::unique_ptr<FormatReader>(std::move(cwa).value());
    }
    case RecordingFormat::kGt3x: {
      auto gt3x = Gt3xReader::open(path);
      if (!gt3x) return gt3x.error();
      return std::unique_ptr<FormatReader>(std::move(gt3x).value());
    }
    case RecordingFormat::kGeneActivBin: {
      auto bin = GeneActivReader::open(path);
      if (!bin) return bin.error();
      return std::unique_ptr<FormatReader>(std::move(bin).value());
    }
  }
  return Error{path + ": unknown recording format"};
}

}  // namespace icocal
