// `record`: any source's samples to a CSV file `t,x,y,z[,temp],flags` whose `#` header comments
// give the device and its units, so that `replay:FILE` and the calibration tools know what they
// read.
#pragma once

#include <cstdio>
#include <iosfwd>
#include <memory>
#include <span>
#include <string>

#include "core/capture/sample.hpp"
#include "core/model/result.hpp"
#include "device/source.hpp"

namespace icocal {

/// Writes samples as CSV. Header comment lines are `# key: value` (device, transport, vid_pid,
/// serial, profile, units, sensitivity_per_g, zero, range_g, rate_hz), then the column header.
class CsvRecorder {
 public:
  /// Creates (truncates) the file. with_temperature adds the `temp` column (°C, "nan" when
  /// unknown); the last column, `flags`, is the SampleFlags as an unsigned integer.
  static Result<CsvRecorder> create(const std::string& path, const DeviceInfo& device,
                                    bool with_temperature);
  CsvRecorder(CsvRecorder&&) noexcept = default;
  CsvRecorder& operator=(CsvRecorder&&) noexcept = default;
  ~CsvRecorder();

  /// Appends samples (axes written as integers when they are whole, else with 9 digits).
  Status write(std::span<const Sample> samples);
  /// Flushes and closes; reports a write error (full disk) that buffered writes hid.
  Status close();
  /// Samples written so far.
  std::size_t written() const { return written_; }

 private:
  struct FileCloser {
    void operator()(std::FILE* f) const;
  };
  CsvRecorder() = default;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::string path_;
  bool with_temperature_ = false;
  std::size_t written_ = 0;
};

/// Device information read back from a recording's header comments.
struct RecordingHeader {
  bool found = false;  ///< the file had an icocal header
  DeviceInfo info;
};

/// Reads the leading `#` comment lines of a recording (stops at the first other line).
RecordingHeader readRecordingHeader(std::istream& in);

}  // namespace icocal
