#pragma once
// Error types of the engine. The command-line tool maps them to exit codes
// (Docs/Formats.md): InputError -> 2 (invalid input), ProcessingError -> 3.
#include <stdexcept>
#include <string>

namespace mtfn {

/// Bad input: a malformed file, a non-rigid matrix, an impossible geometry.
/// The message names what is wrong (and the file, when there is one).
class InputError : public std::runtime_error {
public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// Valid input on which the processing failed (no convergence, too few points).
class ProcessingError : public std::runtime_error {
public:
  explicit ProcessingError(const std::string& what) : std::runtime_error(what) {}
};

} // namespace mtfn
