// The session journal: an append-only file, one JSON object per line, written and fsynced
// at the moment of each change, so a session killed at any point reopens with every pose it
// had captured. Line 1 is the header (device identity and settings); each further line is
// one operation: capture (with the observation), undo, retake, clear, or base / forget base
// (a recording's still bouts the session started from, File → Start from a recording).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/sensor.hpp"
#include "core/capture/session.hpp"
#include "core/model/observation.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// The `format` field of a session file's header line.
inline constexpr const char* kJournalFormat = "icocal-session";
inline constexpr int kJournalVersion = 1;

/// The kinds of change a journal records.
enum class JournalOp { kCapture, kUndo, kRetake, kClear, kBase, kForgetBase };

/// One journaled change to a session's observations.
struct JournalEntry {
  using Op = JournalOp;
  Op op = Op::kCapture;
  Observation observation;  ///< kCapture
  int target = kFreePose;   ///< kRetake
  RecordingBase base;       ///< kBase
};

/// What a session file holds.
struct JournalContents {
  SensorIdentity device;
  SessionOptions options;
  std::vector<JournalEntry> entries;
  /// A last line cut short (the process died while writing it): ignored, and removed when
  /// the file is reopened for appending. It was never a completed capture.
  bool truncated_last_line = false;
  /// Complete lines after the header that could not be read (not JSON, an unknown operation,
  /// a field out of range): skipped and counted; every intact line before and after them is
  /// read, each line being one self-contained change.
  std::size_t damaged_lines = 0;
  std::size_t first_damaged_line = 0;  ///< line number of the first of them (0 when none)
  std::string first_damage;            ///< what was wrong with it, naming the field
  /// For the user: how many lines were lost and why ("" when none were).
  std::string damageSummary() const;
};

/// The largest session file read: 12 poses take about 10 kB, so 16 MiB is no session.
inline constexpr std::size_t kMaxJournalBytes = std::size_t{16} << 20;

/// JSON of the types the journal stores. Doubles keep round-trip precision; NaN and ±Inf
/// (unknown temperature, unlimited range) are written as null and read back as such.
nlohmann::json toJson(const Observation& o);
Result<Observation> observationFromJson(const nlohmann::json& j);
nlohmann::json toJson(const SensorIdentity& d);
Result<SensorIdentity> sensorIdentityFromJson(const nlohmann::json& j);
nlohmann::json toJson(const SessionOptions& o);
Result<SessionOptions> sessionOptionsFromJson(const nlohmann::json& j);
nlohmann::json toJson(const RecordingBase& b);
Result<RecordingBase> recordingBaseFromJson(const nlohmann::json& j);

/// An open session file, appending.
class Journal {
 public:
  /// Creates a new session file with its header line. Refuses a file that exists.
  static Result<std::unique_ptr<Journal>> create(const std::string& path,
                                                 const SensorIdentity& device,
                                                 const SessionOptions& options);
  /// Opens an existing session file for appending (cutting off a truncated last line).
  static Result<std::unique_ptr<Journal>> append(const std::string& path);
  /// Reads a whole session file. Refuses a missing file, one over kMaxJournalBytes, or a
  /// wrong header (naming the field); skips and counts damaged lines after the header.
  static Result<JournalContents> read(const std::string& path);
  /// Rewrites a session file that has damaged lines with only its intact ones, keeping the
  /// original, unchanged, as `PATH.damaged-N` (returned). Changes nothing on failure.
  static Result<std::string> setAsideDamaged(const std::string& path);

  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Appends one entry as a line, then fsyncs. On failure nothing is half-written that a
  /// later read would take for a complete line.
  Status write(const JournalEntry& entry);

  const std::string& path() const { return path_; }

 private:
  Journal(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  Status writeLine(const std::string& line);

  std::string path_;
  int fd_ = -1;
};

}  // namespace icocal
