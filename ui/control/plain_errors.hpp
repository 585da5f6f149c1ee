// Library errors said in plain words for the panel that shows them; the exact message stays
// available on hover. Pure functions, tested in tests/ui/test_plain_errors.cpp.
#pragma once

#include <string>

namespace icocal::ui {

/// One or two sentences a person can act on, from a library error message. Unknown messages
/// pass through unchanged (they are written to be read already).
std::string plainError(const std::string& message);

}  // namespace icocal::ui
