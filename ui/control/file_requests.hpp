// The files the panels ask for with their Browse… buttons: the desktop's file dialog (the portal,
// zenity or kdialog, ui/desktop/file_dialog.hpp) beside the UI thread, or a path typed in the app
// where the desktop has none. The answer comes back as the request it was asked for.
#pragma once

#include <optional>
#include <string>

#include "ui/control/app_state.hpp"
#include "ui/desktop/file_dialog.hpp"

namespace icocal::ui {

/// One dialog at a time.
class FileRequests {
 public:
  /// Opens the dialog of a Browse request (kBrowseExport, kBrowseLoad, kBrowseSession,
  /// kBrowseRecording); false for any other action. `journal_path`: the session's journal, whose
  /// folder the session dialog opens in.
  bool browse(const Request& r, const std::string& journal_path, AppState& state);
  /// Once the user has chosen: the request the dialog was for, with the chosen path. Nothing
  /// while the dialog is open, or when it was cancelled or failed (said in a notice).
  std::optional<Request> poll(AppState& state);

 private:
  void open(const DialogRequest& request, Action then, int index, AppState& state);

  FileDialog dialog_;
  Action then_ = Action::kExport;  ///< what the dialog's answer is for…
  int index_ = -1;                 ///< …and its argument
};

}  // namespace icocal::ui
