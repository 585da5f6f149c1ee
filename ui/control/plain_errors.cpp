#include "ui/control/plain_errors.hpp"

namespace icocal::ui {

namespace {

bool has(const std::string& s, const char* part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

std::string plainError(const std::string& m) {
  if (has(m, "cannot open calibration file") && has(m, "No such file"))
    return "There is no file at that path. Check the folder and the name, or use Browse.";
  if (has(m, "cannot open calibration file") && has(m, "Permission denied"))
    return "You may not read that file (permission denied). Copy it somewhere you can read.";
  if (has(m, "cannot open calibration file") && has(m, "Is a directory"))
    return "That path is a folder: add the file name (…/name.icocal.json).";
  if (has(m, "is not valid JSON") || has(m, "json.exception"))
    return "That file is not a calibration file: it is not even readable as JSON (is it a "
           "recording or another kind of file?).";
  if (has(m, "this is not an icocal calibration file"))
    return "That file is JSON but not an icocal calibration file.";
  if (has(m, "field '"))
    return "That calibration file is damaged or was edited by hand: one of its fields is "
           "wrong. Export it again from the session (hover for the field).";
  if (has(m, "cannot write") && has(m, "disk full"))
    return "The file could not be written: the disk is full.";
  if (has(m, "cannot write"))
    return "The file could not be written there: choose a folder you can write to.";
  if (has(m, "nothing to save yet")) return "Nothing to save yet: capture at least 9 poses first.";
  return m;
}

// A Connect that failed, in the panel's words: the reason without the advice to run
// `icocal devices` (the app lists them itself), then what can be opened now.
std::string connectError(const std::string& spec, std::string message,
                         const std::vector<SourceChoice>& sources) {
  for (std::size_t at; (at = message.find("`icocal devices`")) != std::string::npos;) {
    std::size_t from = at;
    for (const char* before : {"; ", "? ", ": "}) {
      const std::size_t b = message.rfind(before, at);
      if (b != std::string::npos && (from == at || b > from)) from = b;
    }
    if (from != at && message[from] == '?') ++from;  // keep the question mark
    const std::size_t to = message.find(';', at);
    message.erase(from, to == std::string::npos ? std::string::npos : to - from);
  }
  while (!message.empty() && (message.back() == ' ' || message.back() == ';' ||
                              message.back() == ',' || message.back() == ':'))
    message.pop_back();
  const std::string prefix = "cannot open " + spec + ": ";
  if (message.rfind(prefix, 0) == 0) message.erase(0, prefix.size());
  std::string text = "Could not connect to " + spec + ": " + message;
  if (!text.empty() && text.back() != '.' && text.back() != '?') text += '.';
  std::string usable;
  for (const SourceChoice& c : sources) {
    if (!c.note.empty()) continue;
    usable += "\n  " + c.label + " \xe2\x80\x94 " + c.spec;
  }
  text += usable.empty()
              ? "\nNothing else can be opened now: plug the sensor in and wait a few seconds."
              : "\nWhat can be opened now (pick it above, or type its spec):" + usable;
  return text;
}

}  // namespace icocal::ui
