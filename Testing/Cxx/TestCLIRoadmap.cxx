// mtfn roadmap end to end: the tip lands where the chain P T_MT^FG T_Tool^MT puts it.
#include "IO/CalibrationFiles.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using namespace mtfn;
using test::runCli;

TEST(CLI, RoadmapDrawsTheToolAtItsProjection) {
  test::TempDir tmp;
  ASSERT_EQ(
      runCli("phantom torso --size 30 24 30 --spacing 10 10 12 --supersampling 1 -o " + tmp.file("t.nrrd")).exitCode,
      0);
  const std::string dir = tmp.file("case");
  ASSERT_EQ(
      runCli("simulate --ct " + tmp.file("t.nrrd") + " --out " + dir + " --width 200 --height 160 --pixel-spacing 1.5")
          .exitCode,
      0);
  const EvaluationCase c = readCase(dir);
  RegistrationResult pose;
  pose.method = RegistrationMethod::Pose;
  pose.P = c.carm.camera().projectionMatrix(c.truth->FGToSource);
  writeResult(pose, tmp.file("result.json"));
  TrackerCalibrationRecord cal;
  cal.trackerToFG = makeRigid(Eigen::AngleAxisd(0.3, Vec3(0, 0, 1)).toRotationMatrix(), Vec3(10, -20, 150));
  cal.date = utcNowIso8601();
  writeTrackerCalibration(cal, tmp.file("cal.json"));
  // The needle's sensor sits 15 mm above the frame centre; no tip calibration: tip = origin.
  const Vec3 tipFG(5, -3, 15);
  const Mat4 needleToTracker = invertRigid(cal.trackerToFG) * makeTranslation(tipFG);
  std::ofstream(tmp.file("needle.json")) << "{\"NeedleToTracker\": [[" << needleToTracker(0, 0) << ","
                                         << needleToTracker(0, 1) << "," << needleToTracker(0, 2) << ","
                                         << needleToTracker(0, 3) << "],[" << needleToTracker(1, 0) << ","
                                         << needleToTracker(1, 1) << "," << needleToTracker(1, 2) << ","
                                         << needleToTracker(1, 3) << "],[" << needleToTracker(2, 0) << ","
                                         << needleToTracker(2, 1) << "," << needleToTracker(2, 2) << ","
                                         << needleToTracker(2, 3) << "],[0,0,0,1]]}";
  const auto r =
      runCli("roadmap " + dir + " --pose " + tmp.file("result.json") + " --calibration " + tmp.file("cal.json") +
             " --tool-pose " + tmp.file("needle.json") + " -o " + tmp.file("overlay.png"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::stringstream s(r.out);
  std::string word;
  double u, v;
  s >> word >> u >> v;
  const Vec2 expected = c.carm.camera().project(c.truth->FGToSource, tipFG);
  EXPECT_NEAR(u, expected.x(), 1e-3);
  EXPECT_NEAR(v, expected.y(), 1e-3);
  EXPECT_TRUE(std::filesystem::exists(tmp.file("overlay.png")));
  // --projection pnp takes K [R|t] of FGToSource instead of P: give it a P shifted by 7 px in
  // u so the two choices land apart, and only pnp on the truth.
  RegistrationResult both = pose;
  both.FGToSource = c.truth->FGToSource;
  Mat3 shift = Mat3::Identity();
  shift(0, 2) = 7;
  both.P = shift * *pose.P;
  writeResult(both, tmp.file("both.json"));
  const std::string rest = " --calibration " + tmp.file("cal.json") + " --tool-pose " + tmp.file("needle.json") +
                           " -o " + tmp.file("o3.png");
  for (const std::string proj : {"dlt", "pnp"}) {
    const auto rp = runCli("roadmap " + dir + " --pose " + tmp.file("both.json") + " --projection " + proj + rest);
    ASSERT_EQ(rp.exitCode, 0) << rp.err;
    std::stringstream sp(rp.out);
    sp >> word >> u >> v;
    EXPECT_NEAR(u, expected.x() + (proj == "dlt" ? 7 : 0), 1e-3) << proj;
    EXPECT_NEAR(v, expected.y(), 1e-3) << proj;
  }
  // pnp needs FGToSource: result.json holding P alone is refused (exit 2).
  const auto noPose = runCli("roadmap " + dir + " --pose " + tmp.file("result.json") + " --projection pnp" + rest);
  EXPECT_EQ(noPose.exitCode, 2);
  EXPECT_NE(noPose.err.find("FGToSource"), std::string::npos) << noPose.err;
  // A non-rigid tool pose is refused with exit code 2.
  std::ofstream(tmp.file("bad.json")) << "{\"NeedleToTracker\": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}";
  EXPECT_EQ(runCli("roadmap " + dir + " --pose " + tmp.file("result.json") + " --calibration " + tmp.file("cal.json") +
                   " --tool-pose " + tmp.file("bad.json") + " -o " + tmp.file("o2.png"))
                .exitCode,
            2);
}
