// The desktop's own file dialog, run beside the UI thread: the XDG desktop portal's file
// chooser when a portal is on the session bus (ui/desktop/portal_dialog.hpp), else `zenity` (GNOME
// and most desktops) or `kdialog` (KDE) when one is installed, else nothing, and the app falls back
// to a typed path. ICOCAL_FILE_DIALOG=portal|zenity|kdialog|none chooses (tests use none). Also the
// folder the app saves into by default and "Open folder".
#pragma once

#include <future>
#include <optional>
#include <string>
#include <vector>

#include "core/model/result.hpp"

namespace icocal::ui {

enum class DialogKind { kOpen, kSave };

struct DialogRequest {
  DialogKind kind = DialogKind::kOpen;
  std::string title;
  std::string initial_path;  ///< file (save) or folder to start in
  std::string filter_name;   ///< "Calibration files"
  std::string filter_glob;   ///< "*.icocal.json"
};

/// The dialog that will be used: "portal", "zenity", "kdialog", or "" (typed path only).
std::string desktopFileDialog();

/// The command line (argv) that shows `request` with `program` (for the tests).
std::vector<std::string> dialogCommand(const std::string& program, const DialogRequest& request);

/// One dialog at a time, asynchronous: start() spawns it, poll() gives its answer once: the
/// chosen path, "" when cancelled, or an error when the program could not run.
class FileDialog {
 public:
  /// False when no desktop dialog is available (the caller asks for a typed path).
  bool start(const DialogRequest& request);
  bool running() const { return answer_.valid(); }
  std::optional<Result<std::string>> poll();

 private:
  std::future<Result<std::string>> answer_;
};

/// Where exports go by default: $ICOCAL_EXPORT_DIR, else the XDG documents directory
/// (xdg-user-dir DOCUMENTS, ~/Documents) + "/icocal", else ~/icocal. Not created here.
std::string defaultExportDirectory();

/// Opens a folder in the desktop's file manager (xdg-open), detached. An error when there is
/// no xdg-open.
Status openFolder(const std::string& folder);

}  // namespace icocal::ui
