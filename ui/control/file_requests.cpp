#include "ui/control/file_requests.hpp"

#include <filesystem>

#include "core/files/calibration_file.hpp"
#include "ui/desktop/settings.hpp"

namespace icocal::ui {

bool FileRequests::browse(const Request& r, const std::string& journal_path, AppState& state) {
  DialogRequest d;
  switch (r.action) {
    case Action::kBrowseExport:
      d.kind = DialogKind::kSave;
      d.title = "Save the calibration";
      d.initial_path = r.text;
      open(d, Action::kExport, r.index, state);
      return true;
    case Action::kBrowseLoad:
      d.title = "Verify a calibration file";
      d.initial_path = r.text.empty() ? state.export_directory + "/" : r.text;
      d.filter_name = "Calibration files";
      d.filter_glob = std::string("*") + kCalibrationFileExtension;
      open(d, Action::kLoadCalibration, -1, state);
      return true;
    case Action::kBrowseSession:
      d.title = "Open a session (journal)";
      d.initial_path = journal_path.empty()
                           ? stateDirectory() + "/"
                           : std::filesystem::path(journal_path).parent_path().string() + "/";
      d.filter_name = "Session journals";
      d.filter_glob = "*.jsonl";
      open(d, Action::kOpenSession, -1, state);
      return true;
    case Action::kBrowseRecording:
      d.title = "Start from a recording";
      d.initial_path = state.export_directory + "/";
      d.filter_name = "Recordings and autocal results";
      d.filter_glob = "*.cwa *.gt3x *.bin *.csv *.icocal.json";
      open(d, Action::kStartFromRecording, -1, state);
      return true;
    default:
      return false;
  }
}

void FileRequests::open(const DialogRequest& request, Action then, int index, AppState& state) {
  if (dialog_.running()) return;
  then_ = then;
  index_ = index;
  if (dialog_.start(request)) return;
  // No desktop dialog: the path is typed in the app.
  state.path_prompt = PathPrompt{request.title, request.initial_path, then, index};
}

std::optional<Request> FileRequests::poll(AppState& state) {
  auto answer = dialog_.poll();
  if (!answer) return std::nullopt;
  if (!*answer) {
    state.say("The file dialog failed (" + answer->error().message + "): type the path instead",
              10.0);
    return std::nullopt;
  }
  const std::string path = **answer;
  if (path.empty()) return std::nullopt;  // cancelled
  if (then_ == Action::kExport) {
    state.chosen_path = path;
    ++state.chosen_path_revision;
  }
  return Request{then_, path, index_};
}

}  // namespace icocal::ui
