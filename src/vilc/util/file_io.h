#pragma once

// Whole-file reading and atomic writing. A file is written to a temporary
// name in the same directory, flushed to disk and renamed over the target, so
// a reader sees either the old file or the complete new one, never half.

#include <string>

#include "vilc/util/status.h"

namespace vilc {

StatusOr<std::string> ReadTextFile(const std::string& path);

// Writes `contents` to `path` atomically (write temp, fsync, rename).
Status WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace vilc
