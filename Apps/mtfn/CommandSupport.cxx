#include "CommandSupport.h"

#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>

#if __has_include(<malloc.h>)
#include <malloc.h> // mallopt (glibc)
#endif

namespace mtfn::cli {

namespace {
int g_exitCode = Ok;
std::map<std::string, CommandAdder>& registry() {
  static std::map<std::string, CommandAdder> r;
  return r;
}
std::map<std::string, std::map<std::string, CommandAdder>>& subRegistry() {
  static std::map<std::string, std::map<std::string, CommandAdder>> r;
  return r;
}
} // namespace

SubcommandRegistration::SubcommandRegistration(const char* parent, const char* name, CommandAdder add) {
  subRegistry()[parent][name] = add;
}

void addRegisteredSubcommands(CLI::App& parentCommand, const std::string& parent) {
  const auto it = subRegistry().find(parent);
  if (it == subRegistry().end()) return;
  for (const auto& [name, add] : it->second) add(parentCommand);
}

CommandRegistration::CommandRegistration(const char* name, CommandAdder add) { registry()[name] = add; }

void addRegisteredCommands(CLI::App& app) {
  for (const auto& [name, add] : registry()) add(app);
}

void setExitCode(int code) { g_exitCode = code; }
int exitCode() { return g_exitCode; }

void keepFreedBuffersForReuse() {
#ifdef M_MMAP_THRESHOLD
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);
#endif
}

void log(const std::string& message) { std::cerr << "[mtfn] " << message << std::endl; }

ScopedTimer::ScopedTimer(std::string what) : what_(std::move(what)), start_(std::chrono::steady_clock::now()) {}
ScopedTimer::~ScopedTimer() {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f s", seconds());
  log(what_ + ": " + buf);
}
double ScopedTimer::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string resourcesDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("MTFN_RESOURCES")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "mtfluoronav";
    if (fs::is_directory(installed / "Frames")) return installed.string();
  }
  return MTFN_SOURCE_RESOURCES;
}

std::string monitorLayoutPath(const std::string& given) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(given, ec) || given.find('/') != std::string::npos) return given;
  const fs::path bundled = fs::path(resourcesDir()) / "MonitorLayouts" / (given + ".json");
  return fs::exists(bundled, ec) ? bundled.string() : given;
}

} // namespace mtfn::cli
