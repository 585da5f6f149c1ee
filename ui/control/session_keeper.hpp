// The capture session of the app and its journal: reopening the journal at start (after a
// crash the session continues), starting a new session when a different sensor connects
// (the old journal is kept under a dated name), and the set-aside journals that can be
// opened again. One unit so that what happens to a person's captured poses is in one place.
#pragma once

#include <string>
#include <vector>

#include "core/capture/session.hpp"
#include "core/model/result.hpp"
#include "ui/control/app_state.hpp"

namespace icocal::ui {

class SessionKeeper {
 public:
  /// `journal_path` "" keeps the session in memory only.
  explicit SessionKeeper(std::string journal_path);

  /// Reopens the journal if there is one (an unreadable one is set aside with a message),
  /// else starts journaling into it.
  void start(AppState& state);
  /// The sensor in use changed: a session of another sensor is set aside (its journal kept
  /// under a dated name) and a new one starts. Same sensor: nothing changes.
  void useDevice(const SensorIdentity& device, AppState& state);

  /// Would useDevice(device) set the current session aside (it has poses of another sensor)?
  bool wouldSetAside(const SensorIdentity& device) const;
  /// Sets the current session aside (its journal kept under a dated name, listed by
  /// recentSessions()) and starts an empty one for the same sensor.
  void newSession(AppState& state);
  /// Continues a session from a journal (one of recentSessions(), or any session file); the
  /// current one is set aside first. Refuses an unreadable file, losing nothing.
  Status openSession(const std::string& path, AppState& state);
  /// Set-aside sessions next to the journal, newest first (at most `limit`).
  std::vector<RecentSession> recentSessions(std::size_t limit = 8) const;

  Session& session() { return session_; }
  const Session& session() const { return session_; }
  const std::string& journalPath() const { return journal_path_; }

 private:
  void startJournal(AppState& state);
  /// Shows the session's recording base, if it has one, in the Results panel (and clears
  /// the one shown otherwise); returns " and the N still bouts of LABEL" for a message.
  std::string showRecording(AppState& state) const;
  /// Renames the journal to a dated name when it has poses (else removes it); returns the
  /// name it is kept under, "" when nothing was kept.
  std::string setAside();

  Session session_;
  std::string journal_path_;  ///< "" when not journaling
};

}  // namespace icocal::ui
