#pragma once
// Safe writing of detached-header formats (.mhd + .raw/.zraw, .nhdr + .raw/.raw.gz).
// Their writers name the data file after the header, so writing the header to a
// temporary name (AtomicFile.h) would leave it pointing to a temporary data file.
#include <functional>
#include <string>

namespace mtfn {

/// Call `write(file)` with `file` carrying the final file name inside a fresh temporary
/// folder beside `path`; then move the data files next to `path` and the header onto
/// `path` (data first, header last, each an atomic rename), and remove the folder.
/// On any exception the temporary folder is removed and the exception rethrown.
void writeDetachedAtomically(const std::string& path, const std::function<void(const std::string& file)>& write);

} // namespace mtfn
