// A registration cancelled at every stage boundary and, through the CLI, inside each stage
// (Docs/BadInput.md). Mid-stage cancellation in-process is TestRegistrationProgress's
// (CancelDuringTheTranslationSearch, CancelMidCmaEsFromAnotherThread, CancelDuringTheFineStage)
// and SIGINT in CMA-ES through the CLI is TestCLIRegisterCancel's; this file adds:
//  - the request arriving exactly at a boundary: on the last report of a stage (counted in an
//    uncancelled run, which the reports do not change) and on the first report of the next;
//    the next stage must not run, and the call returns the start, not a half result;
//  - SIGINT in the translation search and in the fine stage of `mtfn register`, with a
//    result.json already there: exit 130, "cancelled", that file unchanged, no temporary.
#include "Registration/FluoroCTRegistration.h"
#include "Registration/RegistrationStages.h"
#include "TestRegistrationSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

extern char** environ;

namespace mtfn {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const test::SmallTorso& torso() {
  static const test::SmallTorso t;
  return t;
}

Mat4 offsetStart(const test::SmallTorso& v) {
  Vec6 d;
  d << 1.5 * M_PI / 180, -1 * M_PI / 180, 1 * M_PI / 180, 6, 8, 3;
  return v.moved(d);
}

FluoroCTRegistrationOptions withSearch() {
  FluoroCTRegistrationOptions o;
  o.searchHalfWidthMm = Vec2(10, 10);
  return o;
}

// The last report of each stage, and the first of the next, taken from an uncancelled run.
TEST(FailureCancel, AtEveryStageBoundaryNothingOfTheNextStageRuns) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(41);
  const Mat4 start = offsetStart(v);
  std::map<std::string, int> reports;
  RunControl counting;
  counting.progress = [&](const ProgressUpdate& u) { reports[std::string(u.stage)] += 1; };
  const FluoroCTRegistrationResult full =
      registerFluoroToCT(fixed, v.vols, v.ct.center(), start, withSearch(), counting);
  ASSERT_FALSE(full.cancelled);
  const std::string search(stage_names::translationSearch), coarse(stage_names::coarse), fine(stage_names::fine);
  ASSERT_GT(reports[search], 0);
  ASSERT_GT(reports[coarse], 0);
  ASSERT_GT(reports[fine], 0);
  ASSERT_GT(full.fineEvaluations, 0);

  struct Boundary {
    std::string stage;
    int report; ///< 1-based report of `stage` on which to cancel
    std::string next;
  };
  const std::vector<Boundary> boundaries{
      {search, 1, search}, // the very start
      {search, reports[search], coarse},
      {coarse, 1, coarse},
      {coarse, reports[coarse], fine},
      {fine, 1, fine},
      {fine, reports[fine], "end"},
  };
  for (const Boundary& b : boundaries) {
    SCOPED_TRACE(b.stage + " report " + std::to_string(b.report));
    RunControl control;
    std::map<std::string, int> seen;
    control.progress = [&](const ProgressUpdate& u) {
      if (++seen[std::string(u.stage)] == b.report && u.stage == b.stage) control.cancel.cancel();
    };
    const FluoroCTRegistrationResult r = registerFluoroToCT(fixed, v.vols, v.ct.center(), start, withSearch(), control);
    if (b.next == "end") {
      // The last report of the last stage: the work is done; either answer is right, but a
      // result must then be the full run's, bit for bit.
      if (!r.cancelled) { EXPECT_EQ(r.patientToSource, full.patientToSource); }
      continue;
    }
    EXPECT_TRUE(r.cancelled);
    EXPECT_EQ(r.patientToSource, start) << "a cancelled call returned a half result";
    if (b.stage == search) {
      EXPECT_EQ(r.coarseEvaluations, r.searchEvaluations) << "CMA-ES ran after the cancel";
      EXPECT_LE(r.searchEvaluations, full.searchEvaluations);
    }
    if (b.stage != fine) { EXPECT_EQ(r.fineEvaluations, 0) << "BOBYQA ran after the cancel"; }
    if (b.stage == coarse && b.report == 1) { EXPECT_LT(r.coarseEvaluations, full.coarseEvaluations); }
    if (b.stage == fine) { EXPECT_LT(r.fineEvaluations, full.fineEvaluations); }
  }
}

// ------------------------------------------------------------------ through the CLI

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Start `mtfn register`, send SIGINT once stderr shows `line`, return its wait status
/// (-1 when the line never came within 3 minutes or the process ended first).
int interruptAt(const std::vector<std::string>& registerArgs, const std::string& line, const std::string& err) {
  std::vector<std::string> args{MTFN_CLI, "register"};
  args.insert(args.end(), registerArgs.begin(), registerArgs.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::minutes(3)) {
    if (slurp(err).find(line) != std::string::npos) {
      kill(pid, SIGINT);
      waitpid(pid, &status, 0);
      return status;
    }
    if (waitpid(pid, &status, WNOHANG) == pid) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

TEST(FailureCancel, SigintInTheTranslationSearchAndTheFineStageKeepsThePreviousResult) {
  test::TempDir tmp;
  ASSERT_EQ(test::runCli("phantom torso --size 92 70 100 --spacing 3.2 3.2 4 -o " + tmp.file("torso.nrrd")).exitCode,
            0);
  const std::string caseDir = tmp.file("case");
  const auto s = test::runCli("simulate --ct " + tmp.file("torso.nrrd") + " --out " + caseDir +
                              " --width 1017 --height 1017 --pixel-spacing 0.29 --init-error-mm 4 --init-error-deg 2");
  ASSERT_EQ(s.exitCode, 0) << s.err;
  const std::string out = tmp.file("result.json"), err = tmp.file("stderr.txt");
  const std::string previous = "{\"format\": \"mtfn-result/1\", \"method\": \"ours\", \"status\": \"ok\"}\n";
  struct At {
    std::string line;
    std::vector<std::string> args;
  };
  for (const At& at :
       {At{"translation search:", {caseDir, "--method", "ours", "--search-mm", "40", "40", "--out", out}},
        At{"fine:", {caseDir, "--method", "ours", "--out", out}}}) {
    SCOPED_TRACE(at.line);
    {
      std::ofstream o(out, std::ios::binary | std::ios::trunc);
      o << previous;
    }
    const int status = interruptAt(at.args, at.line, err);
    const std::string e = slurp(err);
    ASSERT_NE(status, -1) << "never reached '" << at.line << "' (or ended before); stderr:\n" << e;
    ASSERT_TRUE(WIFEXITED(status)) << "killed by a signal instead of exiting; stderr:\n" << e;
    EXPECT_EQ(WEXITSTATUS(status), 130) << e;
    EXPECT_NE(e.find("cancelled"), std::string::npos) << e;
    EXPECT_EQ(slurp(out), previous) << "the result already there was replaced";
    for (const auto& f : fs::directory_iterator(tmp.path()))
      EXPECT_EQ(f.path().filename().string().find(".tmp"), std::string::npos) << f.path();
  }
}

} // namespace
} // namespace mtfn
