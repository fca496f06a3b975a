// File helpers. Every file floornav writes goes through WriteFileAtomic (or WriteImageAtomic):
// a temporary file beside the target, flushed, then renamed over it, so a reader never sees a
// half-written file and a failed write leaves the old file intact.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "floornav/core/error.h"

namespace floornav {

Expected<std::string> ReadFile(const std::string& path);
Expected<void> WriteFileAtomic(const std::string& path, std::string_view contents);
// Atomic write through a callback that writes to the temporary path it is given (for libraries
// that only write to a path, like OpenCV's imwrite). The callback returns false on failure.
Expected<void> WriteViaTempFile(const std::string& path,
                                const std::function<bool(const std::string& temp_path)>& write);
// Creates a directory and its parents; fine if it exists.
Expected<void> EnsureDirectory(const std::string& path);

}  // namespace floornav
