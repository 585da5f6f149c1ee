// Making a file's name durable: after creating or renaming a file, fsync the directory that
// holds it, so that a crash does not lose the new entry.
#pragma once

#include <string>

namespace icocal {

/// fsyncs the directory containing `path` ("." for a bare name). Best effort: a directory
/// that cannot be opened or synced is left as it is.
void syncParentDirectory(const std::string& path);

}  // namespace icocal
