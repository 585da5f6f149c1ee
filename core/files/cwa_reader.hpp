// Streaming reader of Axivity AX3/AX6 `.cwa` files (shared/docs/formats.md §1), behind the
// FormatReader interface. Reads the file in 256 KiB chunks (memory does not grow with its
// size) and decodes one 512-byte block per readBlock:
//   - AX3 packed 10-bit (1/256 g), AX3 int16 (256 LSB/g) and AX6 int16 (1/2^(8+A) g with the
//     block's scale code A); the AX6 gyroscope (8000/2^G °/s full scale) into gyro() when
//     ReaderOptions::keep_gyroscope; rate, range and scale from each block;
//   - times: each block's anchor (RTC second + 15-bit fraction, at sample timestampOffset +
//     ⌊frac16·f/65536⌋) and per-sample times interpolated linearly between consecutive anchors
//     of a segment, extrapolated from the nearest anchor pair at its ends (nominal rate for a
//     one-block segment); one block of lookahead (omdata.c's model, formats.md §1.6);
//   - the device wall clock is taken as UTC (the header's time zone field is unused by the
//     firmware): Sample::t is Unix seconds;
//   - temperature per block, raw × 75/256 − 50 °C (cwa::temperatureCelsius);
//   - integrity: a block that does not start "AX", has the wrong length, fails its checksum,
//     has another session id than the header, an unknown layout, more samples than it holds
//     or an impossible date is skipped and counted (FormatReader::counts().damaged, with its
//     offset and reason). A segment also ends on a sequence jump, a change of rate or layout,
//     a "resumed logging" event or a time jump (implied rate off the nominal by more than
//     25 %); where samples were lost (damaged blocks, a sequence jump) or the time jumps by
//     more than 1.5 periods, a TimeGap is recorded and the next sample carries
//     kSampleSequenceGap. A truncated last block gives its whole samples.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/files/format_reader.hpp"

namespace icocal {

class CwaReader final : public FormatReader {
 public:
  static constexpr std::size_t kChunkBytes = std::size_t{256} << 10;
  /// Largest rate deviation from the nominal between two anchors of one segment.
  static constexpr double kMaxRateDeviation = 0.25;

  /// Opens `path` and reads its header. Refuses a missing or unreadable file, one shorter than
  /// the 1024-byte header, or one that does not start with the "MD" header, saying so.
  static Result<std::unique_ptr<CwaReader>> open(const std::string& path,
                                                 const ReaderOptions& options = {});
  ~CwaReader() override;
  CwaReader(const CwaReader&) = delete;
  CwaReader& operator=(const CwaReader&) = delete;

  bool readBlock(std::vector<Sample>& out) override;
  std::span<const std::array<float, 3>> gyro() const override { return gyro_; }

  /// The session id of the header (every block must carry it).
  std::uint32_t sessionId() const { return session_id_; }

 private:
  struct Anchor {
    double g = 0;  ///< sample index in the segment
    double t = 0;  ///< Unix seconds
  };
  struct Block {
    unsigned char bytes[512];
    std::uint64_t offset = 0;  ///< in the file
    std::uint64_t index = 0;   ///< block number (0 = the first after the header)
    std::uint32_t sequence = 0;
    int count = 0;  ///< samples to decode (fewer than stored in a truncated tail)
    std::uint8_t rate_code = 0;
    std::uint8_t layout = 0;  ///< numAxesBPS
    double rate_hz = 0;       ///< nominal
    double t_anchor = 0;      ///< Unix seconds of the anchor sample
    double k = 0;             ///< anchor's sample index, from this block's first sample
    bool resumed = false;     ///< events bit 0
    std::int64_t first = 0;   ///< index of its first sample in the segment
  };

  CwaReader() = default;
  bool refill();
  bool fetch(Block& b);
  std::string validate(const unsigned char* p, std::size_t size, Block& b) const;
  bool continues(const Block& prev, const Block& next, std::string& reason, bool& lost) const;
  void startSegment(Block& b);
  void pushAnchor(const Block& b);
  void emit(const Block& b, std::vector<Sample>& out);

  int fd_ = -1;
  std::string path_;
  ReaderOptions options_;
  std::uint32_t session_id_ = 0;
  std::vector<unsigned char> chunk_;
  std::size_t chunk_pos_ = 0;       ///< next unread byte of chunk_
  std::size_t chunk_end_ = 0;       ///< bytes valid in chunk_
  std::uint64_t chunk_offset_ = 0;  ///< file offset of chunk_[0]
  bool eof_ = false;

  Block blocks_[2];
  int pending_ = -1;  ///< index into blocks_ of the block waiting for its lookahead, -1: none
  std::uint64_t damaged_since_ = 0;  ///< damaged blocks since the last valid one
  std::uint32_t last_sequence_ = 0;
  bool any_block_ = false;

  std::array<Anchor, 4> anchors_{};
  int anchor_count_ = 0;
  std::string gap_reason_;  ///< set when a segment started after lost or jumping data
  bool gap_lost_ = false;   ///< samples were lost (damaged blocks, sequence jump)
  double last_t_ = NAN;     ///< time of the last sample delivered
  std::vector<std::array<float, 3>> gyro_;
};

}  // namespace icocal
