#pragma once
// What every mtfn subcommand shares: exit codes (Docs/Formats.md), progress on stderr,
// where the bundled Resources/ live.
#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <string>

namespace mtfn::cli {

/// Cancelled: interrupted (Ctrl-C) before a result existed, nothing written; 128 + SIGINT,
/// as a shell reports a process that SIGINT ended.
enum ExitCode : int { Ok = 0, Usage = 1, InvalidInput = 2, ProcessingFailed = 3, Flagged = 4, Cancelled = 130 };

/// A subcommand sets this to report "result produced but flagged" (4) without throwing.
void setExitCode(int code);
int exitCode();

/// For the commands that process frame after frame (navigate, the benches): freed image
/// buffers kept for reuse. glibc otherwise maps every buffer above its (adaptive) threshold
/// afresh and faults its pages in again on each frame, ~1 ms per megapixel of float on an
/// idle core, several under load (a 1017^2 float image allocated and filled: 3.7 ms; reused:
/// 0.1 ms; Docs/Decomposition.md). A no-op where the C library has no mallopt.
void keepFreedBuffersForReuse();

/// Progress and timing lines on standard error ("[mtfn] ..."), so --json stdout stays clean.
void log(const std::string& message);

/// Times a step and logs "<what>: <seconds> s" when it ends.
class ScopedTimer {
public:
  explicit ScopedTimer(std::string what);
  ~ScopedTimer();
  double seconds() const;

private:
  std::string what_;
  std::chrono::steady_clock::time_point start_;
};

/// The folder holding Frames/ and Phantoms/: $MTFN_RESOURCES if set, else
/// <exe>/../share/mtfluoronav if it exists (installed), else the source tree's Resources/.
std::string resourcesDir();

/// A monitor layout argument: a file (as given: it exists or names a folder), or the name of a
/// bundled layout, Resources/MonitorLayouts/<name>.json, when that exists; else as given, so
/// the reader's error names what the user typed.
std::string monitorLayoutPath(const std::string& given);

/// Each subcommand lives in its own file in Commands/ and registers itself with a
/// file-scope `static const CommandRegistration reg{"name", &addNameCommand};`.
/// main() adds all registered commands in name order.
using CommandAdder = void (*)(CLI::App& app);
struct CommandRegistration {
  CommandRegistration(const char* name, CommandAdder add);
};
void addRegisteredCommands(CLI::App& app);

/// A command under another command, in a file of its own (e.g. the registration
/// experiments under "experiment"): `const SubcommandRegistration reg{"experiment",
/// "angles", &addAngles};`. The parent's adder calls addRegisteredSubcommands(*itself,
/// "experiment") after adding its own.
struct SubcommandRegistration {
  SubcommandRegistration(const char* parent, const char* name, CommandAdder add);
};
void addRegisteredSubcommands(CLI::App& parentCommand, const std::string& parent);

} // namespace mtfn::cli
