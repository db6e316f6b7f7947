// Failure injection on the output side (Docs/BadInput.md): the mtfn tool writing into a
// full disk and into a read-only folder. The full disk is made three ways: RLIMIT_FSIZE
// (`ulimit -f`, with SIGXFSZ ignored so that a write fails with EFBIG as on a full disk,
// anywhere) and a 64 KiB tmpfs (ENOSPC, where the test may mount one). Oracle: exit 2 naming the output, no file left under the output's name (nor
// a temporary one), and a file that was there before unchanged; never exit 0.
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/mount.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using mtfn::test::CommandResult;
using mtfn::test::runCli;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Run mtfn through bash with `prelude` (ulimit, ...) first; optionally as user nobody.
/// Its stderr goes through a pipe, which RLIMIT_FSIZE does not limit, so the message of a
/// command that cannot write a byte still comes back.
CommandResult runShell(const std::string& prelude, const std::string& args, bool asNobody = false) {
  mtfn::test::TempDir tmp;
  const std::string out = tmp.file("out"), err = tmp.file("err"), rc = tmp.file("rc");
  if (asNobody) fs::permissions(tmp.path(), fs::perms::all); // nobody writes its stdout here
  const std::string who = asNobody ? "setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
  const std::string cmd = "(" + who + "bash -c \"" + prelude + "; exec '" + MTFN_CLI + "' " + args + "\" 2>&1 >'" +
                          out + "'; echo $? >'" + rc + "') | cat >'" + err + "'";
  const int status = std::system(cmd.c_str());
  const std::string code = slurp(rc);
  return {WIFEXITED(status) && !code.empty() ? std::atoi(code.c_str()) : -1, slurp(out), slurp(err)};
}

/// Names in a folder (recursively), sorted.
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names.push_back(fs::relative(e.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

/// No name in `dir` that a writer's temporary file or folder would have (".X.tmpPID_N...").
void expectNoTemporaries(const fs::path& dir) {
  for (const std::string& n : listing(dir)) EXPECT_EQ(n.find(".tmp"), std::string::npos) << "left behind: " << n;
}

const std::string kCt = "phantom torso --size 46 35 50 --spacing 6.4 6.4 8";


/// A small case to write results for (CT, fluoro, carm, frame, init, truth), large enough
/// in pixels for `mtfn pose` to find the fiducials.
struct SmallCase {
  mtfn::test::TempDir dir;
  std::string ct = dir.file("ct.nrrd"), folder = dir.file("case");
  SmallCase() {
    const CommandResult p = runCli(kCt + " -o " + ct);
    EXPECT_EQ(p.exitCode, 0) << p.err;
    const CommandResult s = runCli("simulate --ct " + ct + " --out " + folder +
                                   " --width 512 --height 512 --pixel-spacing 0.58 --photons 2000");
    EXPECT_EQ(s.exitCode, 0) << s.err;
  }
};

/// One case for every test of this file (simulating it takes seconds).
SmallCase& smallCase() {
  static SmallCase c;
  return c;
}

// Every kind of file the tool writes, on a disk that is full after 4 KiB: each command exits
// 2, names its output and leaves nothing under the output's name.
TEST(FailureOutput, FullDiskLeavesNoFileLookingComplete) {
  SmallCase& c = smallCase();
  mtfn::test::TempDir out;
  const std::string limit = "trap '' XFSZ; ulimit -f 4"; // 4 KiB, then EFBIG as on a full disk
  struct Write {
    std::string args, output;
  };
  const std::vector<Write> writes{
      {kCt + " -o " + out.file("ct.nrrd"), out.file("ct.nrrd")},
      {kCt + " -o " + out.file("ct.mha"), out.file("ct.mha")},
      {kCt + " -o " + out.file("ct.nii"), out.file("ct.nii")},
      {kCt + " -o " + out.file("ct.nii.gz"), out.file("ct.nii.gz")},
      {kCt + " -o " + out.file("ct.nhdr"), out.file("ct.nhdr")},
      {kCt + " -o " + out.file("ct.mhd"), out.file("ct.mhd")},
      {"simulate --ct " + c.ct + " --out " + out.file("case") + " --width 256 --height 256 --pixel-spacing 1.2",
       out.file("case")},
      {"simulate --ct " + c.ct + " --out " + out.file("case16") +
           " --width 256 --height 256 --pixel-spacing 1.2 --domain display",
       out.file("case16")},
      {"drr --ct " + c.ct + " --carm " + c.folder + "/carm.json --pose " + c.folder + "/truth.json -o " +
           out.file("drr.mha"),
       out.file("drr.mha")},
      {"drr --ct " + c.ct + " --carm " + c.folder + "/carm.json --pose " + c.folder + "/truth.json -o " +
           out.file("drr.tif"),
       out.file("drr.tif")},
  };
  for (const Write& w : writes) {
    SCOPED_TRACE(w.args);
    const CommandResult r = runShell(limit, w.args);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find(w.output), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("disk full"), std::string::npos) << r.err;
    // Nothing under the output's name: a case folder may stay as the empty folder it
    // created first, which no reader takes for a case.
    if (fs::is_directory(w.output)) {
      EXPECT_TRUE(listing(w.output).empty()) << w.output;
    } else {
      EXPECT_FALSE(fs::exists(w.output)) << w.output;
    }
    expectNoTemporaries(out.path());
  }
  // The data files of the detached headers went too.
  for (const std::string& n : listing(out.path()))
    EXPECT_TRUE(n.rfind("ct.", 0) != 0 || n.find("targets.csv") != std::string::npos) << "left behind: " << n;
}

// A small JSON result on a disk with no room at all; the result that was there stays.
TEST(FailureOutput, FullDiskKeepsThePreviousResult) {
  SmallCase& c = smallCase();
  const std::string result = c.dir.file("result.json");
  {
    std::ofstream o(result);
    o << "{\"previous\": true}\n";
  }
  const std::string before = slurp(result);
  for (const std::string& args :
       {"pose " + c.folder + " -o " + result, "frame generate -o " + result,
        "register " + c.folder + " --method pose-only --correction " + c.folder + "/init.json --out " + result}) {
    SCOPED_TRACE(args);
    const CommandResult r = runShell("trap '' XFSZ; ulimit -f 0", args);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find(result), std::string::npos) << r.err;
    EXPECT_EQ(slurp(result), before) << "the previous result was damaged";
    expectNoTemporaries(c.dir.path());
  }
}

// An output whose folder is a plain file, or does not exist.
TEST(FailureOutput, OutputFolderThatIsAFileOrMissing) {
  mtfn::test::TempDir out;
  const std::string file = out.file("plain");
  {
    std::ofstream o(file);
    o << "x";
  }
  for (const std::string& target : {file + "/ct.nrrd", out.file("missing/sub/ct.nrrd")}) {
    const CommandResult r = runCli(kCt + " -o " + target);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find(target), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(file), "x");
}

// A real full disk: a 64 KiB tmpfs (needs CAP_SYS_ADMIN, else skipped).
class TinyTmpfs {
public:
  TinyTmpfs() { mounted_ = ::mount("tmpfs", dir_.path().c_str(), "tmpfs", 0, "size=64k") == 0; }
  ~TinyTmpfs() {
    if (mounted_) ::umount2(dir_.path().c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  std::string file(const std::string& name) const { return dir_.file(name); }
  const fs::path& path() const { return dir_.path(); }

private:
  mtfn::test::TempDir dir_;
  bool mounted_ = false;
};

TEST(FailureOutput, RealFullTmpfs) {
  TinyTmpfs disk;
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (not root or no CAP_SYS_ADMIN)";
  SmallCase& c = smallCase();
  // Fill the disk to the last few KiB, as a long session would.
  {
    std::ofstream fill(disk.file("filler.bin"), std::ios::binary);
    const std::string block(1024, 'f');
    for (int i = 0; i < 60 && fill; ++i) fill << block;
  }
  for (const char* name : {"ct.nrrd", "ct.nii.gz", "ct.mhd"}) {
    const CommandResult r = runCli(kCt + " -o " + disk.file(name));
    EXPECT_EQ(r.exitCode, 2) << name << ": " << r.err;
    EXPECT_FALSE(fs::exists(disk.file(name))) << name;
  }
  const CommandResult s =
      runCli("simulate --ct " + c.ct + " --out " + disk.file("case") + " --width 256 --height 256 --pixel-spacing 1.2");
  EXPECT_EQ(s.exitCode, 2) << s.err;
  EXPECT_TRUE(listing(disk.file("case")).empty());
  const CommandResult p = runCli("pose " + c.folder + " -o " + disk.file("result.json"));
  // result.json is small: it may fit in what is left; then it must be complete.
  if (p.exitCode == 0) {
    EXPECT_TRUE(nlohmann::json::accept(slurp(disk.file("result.json"))));
  } else {
    EXPECT_EQ(p.exitCode, 2) << p.err;
  }
  expectNoTemporaries(disk.path());
}

// A read-only folder: permissions (as user nobody when the test runs as root, who ignores
// them) and a read-only mount.
TEST(FailureOutput, ReadOnlyFolderIsAnInputErrorNamingTheOutput) {
  SmallCase& c = smallCase();
  mtfn::test::TempDir out;
  const fs::path ro = out.path() / "ro";
  fs::create_directory(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                          fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(c.dir.path(), fs::perms::all, fs::perm_options::add); // nobody reads the case
  const bool root = ::geteuid() == 0;
  for (const std::string& args :
       {kCt + " -o " + (ro / "ct.nrrd").string(), "frame generate -o " + (ro / "frame.json").string(),
        "simulate --ct " + c.ct + " --out " + (ro / "case").string() + " --width 64 --height 64 --pixel-spacing 4",
        "pose " + c.folder + " -o " + (ro / "result.json").string()}) {
    SCOPED_TRACE(args);
    const CommandResult r = runShell("true", args, root);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find((ro).string()), std::string::npos) << r.err;
    EXPECT_TRUE(listing(ro).empty());
  }
  TinyTmpfs mount;
  if (!mount.mounted()) return;
  ASSERT_EQ(::mount("tmpfs", mount.path().c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, "size=64k"), 0);
  const CommandResult r = runCli(kCt + " -o " + mount.file("ct.nrrd"));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find(mount.file("ct.nrrd")), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Read-only"), std::string::npos) << r.err;
}

} // namespace
