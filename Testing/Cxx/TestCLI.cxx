// The mtfn tool end to end: exit codes (Docs/Formats.md), phantoms, simulated case folders.
#include "Core/Error.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Simulation/CaseScenario.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace mtfn;
using test::runCli;

TEST(CLI, VersionHelpAndUsageErrors) {
  const auto v = runCli("--version");
  EXPECT_EQ(v.exitCode, 0);
  EXPECT_NE(v.out.find("mtfn " MTFN_VERSION), std::string::npos);
  EXPECT_EQ(runCli("").exitCode, 1); // a subcommand is required
  EXPECT_EQ(runCli("no-such-command").exitCode, 1);
  EXPECT_EQ(runCli("phantom torso").exitCode, 1); // --out missing
  for (const char* cmd : {"phantom", "simulate", "demo", "info"}) {
    const auto h = runCli(std::string(cmd) + " --help");
    EXPECT_EQ(h.exitCode, 0) << cmd;
    EXPECT_NE(h.out.find("Options"), std::string::npos) << cmd;
  }
}

TEST(CLI, PhantomTorsoWritesCTAndTargets) {
  test::TempDir tmp;
  const auto r = runCli("phantom torso --size 40 32 48 --spacing 7.3 7 8 -o " + tmp.file("t.nrrd"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("generated torso phantom"), std::string::npos); // it prints its time
  const VolumeF v = readVolume(tmp.file("t.nrrd"));
  EXPECT_EQ(v.size, (std::array<int, 3>{40, 32, 48}));
  EXPECT_DOUBLE_EQ(v.spacing.x(), 7.3);
  for (float x : v.voxels) ASSERT_EQ(x, std::nearbyint(x)); // int16 HU
  EXPECT_FALSE(readTargets(tmp.file("t.stent_targets.csv")).empty());
  EXPECT_FALSE(readTargets(tmp.file("t.bone_targets.csv")).empty());
}

TEST(CLI, SimulateWritesACompleteCase) {
  test::TempDir tmp;
  ASSERT_EQ(
      runCli("phantom torso --size 73 56 80 --spacing 4 4 5 --supersampling 2 -o " + tmp.file("torso.nrrd")).exitCode,
      0);
  const std::string caseDir = tmp.file("cases/lao10");
  const auto r = runCli("simulate --ct " + tmp.file("torso.nrrd") + " --out " + caseDir +
                        " --primary 10 --secondary -5 --width 160 --height 128 --pixel-spacing 1.8 --seed 4"
                        " --init-error-mm 6 --init-error-deg 2");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const EvaluationCase c = readCase(caseDir);
  // The CT is linked relatively, not copied.
  EXPECT_TRUE(std::filesystem::is_symlink(c.ctPath));
  EXPECT_TRUE(std::filesystem::read_symlink(c.ctPath).is_relative());
  EXPECT_EQ(c.carm.width, 160);
  EXPECT_EQ(c.fluoroLineIntegral.cols, 160);
  ASSERT_TRUE(c.truth);
  EXPECT_EQ(c.frame.fiducials.size(), 19u);
  EXPECT_FALSE(c.targets.empty());
  // Poses are those of the scenario.
  CaseScenario s;
  s.primaryDeg = 10;
  s.secondaryDeg = -5;
  s.initErrorMm = 6;
  s.initErrorDeg = 2;
  s.seed = 4;
  const CasePoses p = makeCasePoses(s, readVolume(c.ctPath).center());
  EXPECT_LT((c.truth->PatientToSource - p.patientToSource).norm(), 1e-9);
  EXPECT_LT((c.initPatientToFG - p.initPatientToFG).norm(), 1e-9);
  // The display image maps back to line integrals in the body's range (counts >= 1).
  double lo, hi;
  cv::minMaxLoc(c.fluoroLineIntegral, &lo, &hi);
  EXPECT_GE(lo, 0.0 - 0.2);
  EXPECT_LE(hi, std::log(2000.0) + 1e-4);
}

TEST(CLI, BadInputGivesExitCode2AndNamesTheFile) {
  test::TempDir tmp;
  const std::string bad = tmp.file("broken.nrrd");
  std::ofstream(bad) << "NRRD0004\ntype: what\n";
  const auto r = runCli("simulate --ct " + bad + " --out " + tmp.file("c"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("broken.nrrd"), std::string::npos) << r.err;
  const std::string frame = tmp.file("frame.json");
  std::ofstream(frame) << R"({"fiducials": [{"id": 1, "layer": "up", "center": [0,0,0], "diameter": 4}]})";
  const auto f = runCli("phantom frame --frame " + frame + " -o " + tmp.file("f.nrrd"));
  EXPECT_EQ(f.exitCode, 2);
  EXPECT_NE(f.err.find("fiducials[0].layer"), std::string::npos) << f.err;
}

TEST(CLI, CaseWithWrongImageSizeIsRefused) {
  test::TempDir tmp;
  ASSERT_EQ(
      runCli("phantom torso --size 30 24 30 --spacing 10 10 12 --supersampling 1 -o " + tmp.file("t.nrrd")).exitCode,
      0);
  const std::string dir = tmp.file("case");
  ASSERT_EQ(
      runCli("simulate --ct " + tmp.file("t.nrrd") + " --out " + dir + " --width 64 --height 64 --pixel-spacing 4.5")
          .exitCode,
      0);
  CArmSpec carm = readCArm(dir + "/carm.json");
  carm.width = 65;
  writeCArm(carm, dir + "/carm.json");
  try {
    readCase(dir);
    FAIL() << "no error";
  } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find("65x64"), std::string::npos) << e.what(); }
}
