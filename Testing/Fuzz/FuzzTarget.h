#pragma once
// What every fuzz target checks (Docs/Reliability.md): a parser given any bytes either
// returns a value or throws the project's InputError. Any other exception, a crash (ASan,
// UBSan), a leak (LSan) or a hang (libFuzzer's -timeout) is a finding: here another
// exception, or a broken promise of a returned value, aborts with what went wrong, so that
// libFuzzer (or the smoke driver, FuzzDriver.cxx) stops and keeps the input.
#include "Core/Error.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>
#include <typeinfo>

namespace mtfn::fuzz {

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::abort();
}

/// Run parse(); true when it returned, false when it threw InputError; a finding otherwise.
template <class Parse>
bool returnsOrInputError(const char* parser, Parse&& parse) {
  try {
    parse();
    return true;
  } catch (const InputError&) { return false; } catch (const std::exception& e) {
    finding(std::string(parser) + " threw " + typeid(e).name() + " instead of InputError: " + e.what());
  } catch (...) { finding(std::string(parser) + " threw a non-standard exception"); }
}

/// A check on a value a parser returned: a silent wrong answer is a finding too.
inline void require(bool ok, const char* parser, const char* what) {
  if (!ok) finding(std::string(parser) + " returned a value that breaks its promise: " + what);
}

inline std::string text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

} // namespace mtfn::fuzz

// libFuzzer's entry point, defined once per target.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
