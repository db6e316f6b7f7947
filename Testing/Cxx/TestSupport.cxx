#include "TestSupport.h"

#include "Core/Error.h"

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

namespace mtfn::test {

TempDir::TempDir() {
  static std::atomic<int> n{0};
  path_ = std::filesystem::temp_directory_path() / ("mtfn_test_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(n++) + "_" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string sharedData(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(MTFN_SHARED_DATA) / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
} // namespace

void expectInputError(const std::function<void()>& f, const std::string& path, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << path << " (" << what << ")";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << "message lacks the path: " << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "message lacks '" << what << "': " << msg;
  } catch (const std::exception& e) { ADD_FAILURE() << "not an InputError for " << path << ": " << e.what(); }
}

CommandResult runCli(const std::string& args) {
  TempDir tmp;
  const std::string out = tmp.file("out"), err = tmp.file("err");
  const std::string cmd = std::string("'") + MTFN_CLI + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return {code, slurp(out), slurp(err)};
}

} // namespace mtfn::test
