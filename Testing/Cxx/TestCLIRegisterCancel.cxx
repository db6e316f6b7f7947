// `mtfn register` interrupted by SIGINT (Ctrl-C) while CMA-ES runs: it stops, says
// "cancelled" on stderr, exits 130 and writes no result.json. Also its progress lines.
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace {

using mtfn::test::runCli;
using Clock = std::chrono::steady_clock;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CLIRegisterCancel, SigintMidCmaEsExits130WithoutAResult) {
  mtfn::test::TempDir tmp;
  ASSERT_EQ(runCli("phantom torso --size 92 70 100 --spacing 3.2 3.2 4 -o " + tmp.file("torso.nrrd")).exitCode, 0);
  const std::string caseDir = tmp.file("case");
  const auto s = runCli("simulate --ct " + tmp.file("torso.nrrd") + " --out " + caseDir +
                        " --width 1017 --height 1017 --pixel-spacing 0.29 --init-error-mm 4 --init-error-deg 2");
  ASSERT_EQ(s.exitCode, 0) << s.err;

  // Stage 0 on: three CMA-ES runs after the grid, so the coarse stage lasts long after its
  // first progress line.
  const std::string out = tmp.file("result.json"), err = tmp.file("stderr.txt");
  std::vector<std::string> args{MTFN_CLI,      "register", caseDir, "--method", "ours",
                                "--search-mm", "20",       "20",    "--out",    out};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);

  // Wait for the coarse stage's progress (at most 2 minutes), then interrupt.
  const auto t0 = Clock::now();
  bool inCoarse = false;
  int status = 0;
  while (Clock::now() - t0 < std::chrono::minutes(2)) {
    if (slurp(err).find("coarse:") != std::string::npos) {
      inCoarse = true;
      break;
    }
    if (waitpid(pid, &status, WNOHANG) == pid) break; // ended early: reported below
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!inCoarse) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    FAIL() << "no coarse-stage progress line; stderr:\n" << slurp(err);
  }
  const auto interrupted = Clock::now();
  ASSERT_EQ(kill(pid, SIGINT), 0);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::cout << "mtfn register ended " << std::chrono::duration<double, std::milli>(Clock::now() - interrupted).count()
            << " ms after SIGINT (figure, not checked; includes the process's exit)\n";
  const std::string e = slurp(err);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by a signal instead of exiting; stderr:\n" << e;
  EXPECT_EQ(WEXITSTATUS(status), 130) << e;
  EXPECT_NE(e.find("cancelled"), std::string::npos) << e;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_NE(e.find("translation search:"), std::string::npos) << e; // progress lines, by stage
}

} // namespace
