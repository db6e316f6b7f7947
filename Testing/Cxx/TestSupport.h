#pragma once
// Small helpers shared by the tests: temporary folders, the real data beside the project.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

namespace mtfn::test {

// GCC defines __SANITIZE_ADDRESS__ / __SANITIZE_THREAD__, clang answers __has_feature.
#if defined(__has_feature)
#define MTFN_TEST_HAS_FEATURE(x) __has_feature(x)
#else
#define MTFN_TEST_HAS_FEATURE(x) 0
#endif

/// Built with AddressSanitizer (Docs/Reliability.md): memory figures then include its quarantine.
#if defined(__SANITIZE_ADDRESS__) || MTFN_TEST_HAS_FEATURE(address_sanitizer)
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif

/// Built with ThreadSanitizer (Docs/Reliability.md): everything runs 5-15 times slower, so
/// the tests that wait for a live session to cover its path give it longer.
#if defined(__SANITIZE_THREAD__) || MTFN_TEST_HAS_FEATURE(thread_sanitizer)
inline constexpr bool kThreadSanitizer = true;
#else
inline constexpr bool kThreadSanitizer = false;
#endif

/// A fresh, empty folder removed when the object goes away.
class TempDir {
public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
  std::filesystem::path path_;
};

/// Path of a file under ../shared/data, or "" when it is absent.
std::string sharedData(const std::string& relative);

/// Expect f() to throw InputError whose message names `path` and contains `what`.
void expectInputError(const std::function<void()>& f, const std::string& path, const std::string& what);

/// Run the mtfn tool with arguments; returns its exit code, stdout and stderr.
struct CommandResult {
  int exitCode;
  std::string out, err;
};
CommandResult runCli(const std::string& args);

} // namespace mtfn::test

/// Skip the current test, with a message, when a shared data file is absent.
#define MTFN_REQUIRE_SHARED(var, rel)                    \
  const std::string var = ::mtfn::test::sharedData(rel); \
  if (var.empty()) GTEST_SKIP() << "shared data " << rel << " not found under " MTFN_SHARED_DATA
