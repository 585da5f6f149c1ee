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

}  // namespace icocal::ui
