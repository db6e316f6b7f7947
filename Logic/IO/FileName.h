#pragma once
// File-name tests shared by the readers and writers that choose a format by extension.
#include <algorithm>
#include <cctype>
#include <string>

namespace mtfn {

/// Whether `path` ends with `extension` (for example ".nii.gz"), ignoring letter case.
inline bool hasExtension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  return std::equal(extension.rbegin(), extension.rend(), path.rbegin(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
  });
}

} // namespace mtfn
