#pragma once
// Write-then-rename, so a reader never sees a half-written file and an interrupted
// write never destroys the previous version.
#include <functional>
#include <string>

namespace mtfn {

/// Path of a temporary sibling of `path` (same folder, so the rename is atomic),
/// keeping the extension so that format-by-extension writers still work.
std::string temporarySibling(const std::string& path);

/// Call `write(tmp)` with a temporary sibling path, then rename it onto `path`.
/// On any exception the temporary file is removed and the exception rethrown.
void writeAtomically(const std::string& path, const std::function<void(const std::string& tmpPath)>& write);

/// Write text (JSON, CSV) atomically.
void writeTextAtomically(const std::string& path, const std::string& text);

} // namespace mtfn
