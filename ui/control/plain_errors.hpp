// Library errors said in plain words for the panel that shows them; the exact message stays
// available on hover. Pure functions, tested in tests/ui/test_plain_errors.cpp.
#pragma once

#include <string>
#include <vector>

#include "ui/control/app_state.hpp"

namespace icocal::ui {

/// One or two sentences a person can act on, from a library error message. Unknown messages
/// pass through unchanged (they are written to be read already).
std::string plainError(const std::string& message);

/// A Connect that failed, in the Device panel's words: the reason without the advice to run
/// `icocal devices` (the app lists the sources itself), then what can be opened now.
std::string connectError(const std::string& spec, std::string message,
                         const std::vector<SourceChoice>& sources);

}  // namespace icocal::ui
