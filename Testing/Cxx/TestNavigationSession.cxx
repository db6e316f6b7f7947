// The navigation session on synthetic inputs: the frame's analytic image seen on a monitor,
// tool and reference samples as plain values. Oracles: the closed-form Eq. 2 tip (without
// a CT the C-arm pose cancels out of Eq. 2), the true projection of the tip (Eq. 1, through
// the pose the session estimated from the fiducials), and the flags for situations made on
// purpose (stale, tool status, missing fiducials, a reference that moved, a suspect cost).
#include "Core/Error.h"
#include "Navigation/NavigationSession.h"
#include "Simulation/FrameProjector.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

using namespace mtfn;

namespace {

const CArmSpec& smallCArm() {
  static const CArmSpec c = [] {
    CArmSpec s;
    s.width = s.height = 512;
    s.pixelSpacing = Vec2(0.58, 0.58);
    s.sid = 1000;
    return s;
  }();
  return c;
}

/// The monitor's 8-bit picture of the frame at a pose: v = 255 exp(-L) (gamma 1).
cv::Mat monitorImage(const Mat4& fgToSource, bool fiducials = true) {
  FrameMaterials m;
  m.fiducials = fiducials;
  const cv::Mat L = frameLineIntegral(test::bundledFrame(), smallCArm().camera(), fgToSource, m);
  cv::Mat e, v;
  cv::exp(-L, e);
  e.convertTo(v, CV_8U, 255.0);
  return v;
}

NavigationConfig config() {
  NavigationConfig c;
  c.carm = smallCArm();
  c.frame = test::bundledFrame();
  c.trackerToFG = makeRigid(rotationFromEulerXYZ(Vec3(0, 0, 0.2)), Vec3(15, -40, -65));
  c.initialPatientToFG = makeRigid(rotationFromEulerXYZ(Vec3(0.05, -0.1, 0.02)), Vec3(3, -120, 80));
  c.target = Vec3(10, 20, 30);
  return c;
}

TrackerSample sample(const Mat4& toolToTracker, double t, NavClock::time_point received,
                     const std::string& status = "OK") {
  return TrackerSample{toolToTracker, status, t, received};
}

Mat4 viewAt(double primaryDeg) {
  const Mat4 fgToTable = fgToLPSNominal(Vec3::Zero());
  const Vec3 iso = transformPoint(fgToTable, Vec3(0, 0, 20));
  return invertRigid(sourceToLPSFromAngles(primaryDeg * M_PI / 180, 0, 600, iso)) * fgToTable;
}

} // namespace

TEST(NavigationSession, Eq1AndEq2OnASyntheticShot) {
  const NavigationConfig c = config();
  NavigationSession s(c, nullptr);
  const Mat4 view = viewAt(4);
  const auto now = NavClock::now();
  EXPECT_TRUE(s.onFrame({monitorImage(view), 10.0, now}));
  EXPECT_FALSE(s.onFrame({monitorImage(view), 10.1, now})) << "the same image is not a new shot";
  ASSERT_TRUE(s.waitIdle(60));
  const auto reports = s.shotReports();
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_TRUE(reports[0].poseOk) << (reports[0].notes.empty() ? "" : reports[0].notes[0]);
  EXPECT_GE(reports[0].fiducials, 12);

  std::mt19937_64 rng(3);
  for (int k = 0; k < 10; ++k) {
    const Mat4 tool = test::perturbation(rng, 40, 60) * makeTranslation(Vec3(0, 0, 80));
    const NavigationState st = s.onToolSample(sample(tool, 10.2 + k * 0.025, NavClock::now()));
    ASSERT_TRUE(st.haveCalibration);
    EXPECT_TRUE(st.flags.empty()) << st.flags[0];
    // Eq. 2 without a CT: (FGToSource PatientToFG)^-1 FGToSource TrackerToFG ToolToTracker.
    const Vec3 expected = transformPoint(invertRigid(c.initialPatientToFG) * c.trackerToFG * tool, c.tipInTool);
    EXPECT_LT((st.eq2.tip - expected).norm(), 1e-9);
    ASSERT_TRUE(st.eq2.targetDistanceMm);
    EXPECT_NEAR(*st.eq2.targetDistanceMm, (expected - *c.target).norm(), 1e-9);
    EXPECT_LT((st.planes[0].origin - expected).norm(), 1e-9);
    // Eq. 1 against the true camera: within 2 px (1.2 mm; the pose comes from the fiducials).
    const Vec2 truth = smallCArm().camera().project(view, transformPoint(c.trackerToFG * tool, c.tipInTool));
    EXPECT_LT((st.eq1.tip - truth).norm(), 2.0);
  }
}

TEST(NavigationSession, StaleAndToolStatus) {
  NavigationSession s(config(), nullptr);
  const auto t0 = NavClock::now();
  EXPECT_TRUE(s.state(t0).hasFlag("no_tool"));
  EXPECT_TRUE(s.state(t0).hasFlag("no_shot"));
  s.onFrame({monitorImage(viewAt(4)), 1.0, t0});
  ASSERT_TRUE(s.waitIdle(60));
  const Mat4 tool = makeTranslation(Vec3(0, 0, 80));
  s.onToolSample(sample(tool, 1.0, t0));
  EXPECT_FALSE(s.state(t0 + std::chrono::milliseconds(400)).hasFlag("stale_tool"));
  EXPECT_TRUE(s.state(t0 + std::chrono::milliseconds(600)).hasFlag("stale_tool")) << "no transform for > 0.5 s";
  EXPECT_TRUE(s.onToolSample(sample(tool, 1.1, t0, "MISSING")).hasFlag("tool_not_ok"));
  EXPECT_FALSE(s.onToolSample(sample(tool, 1.2, t0, "")).hasFlag("tool_not_ok")) << "v1 senders say nothing";
}

TEST(NavigationSession, MissingFiducialsKeepsTheLastCalibration) {
  const NavigationConfig c = config();
  NavigationSession s(c, nullptr);
  const auto now = NavClock::now();
  s.onFrame({monitorImage(viewAt(4)), 1.0, now});
  ASSERT_TRUE(s.waitIdle(60));
  const Mat4 tool = makeTranslation(Vec3(5, 0, 80));
  const NavigationState before = s.onToolSample(sample(tool, 1.0, now));
  s.onFrame({monitorImage(viewAt(8), false), 2.0, now}); // a shot without the fiducials
  ASSERT_TRUE(s.waitIdle(60));
  const NavigationState after = s.onToolSample(sample(tool, 2.0, NavClock::now()));
  EXPECT_TRUE(after.hasFlag("missing_fiducials"));
  EXPECT_EQ(after.shot, 1);
  EXPECT_LT((after.eq1.tip - before.eq1.tip).norm(), 1e-9) << "the last good projection stays in use";
  EXPECT_LT((after.eq2.tip - before.eq2.tip).norm(), 1e-9);
}

TEST(NavigationSession, ReferenceMovedBetweenShotsMatchedByTimestamp) {
  NavigationConfig c = config();
  c.trackerTimeOffset = 0.5; // tracker clock 0.5 s behind the image's
  NavigationSession s(c, nullptr);
  const auto now = NavClock::now();
  const Mat4 ref = makeTranslation(Vec3(0, 70, 12));
  const Mat4 moved = makeTranslation(Vec3(4, 70, 12));
  s.onReferenceSample(sample(ref, 0.5, now));
  s.onFrame({monitorImage(viewAt(4)), 1.0, now}); // matches the sample at 0.5 + 0.5
  ASSERT_TRUE(s.waitIdle(60));
  // A moved sample far from the next shot's moment, the unmoved one at it: no flag.
  s.onReferenceSample(sample(moved, 2.0, now));
  s.onReferenceSample(sample(ref, 4.5, now));
  s.onFrame({monitorImage(viewAt(8)), 5.0, now});
  ASSERT_TRUE(s.waitIdle(60));
  EXPECT_FALSE(s.onToolSample(sample(Mat4::Identity(), 5.0, NavClock::now())).hasFlag("frame_or_patient_moved"));
  // Now the reference at the shot's moment has moved 4 mm.
  s.onReferenceSample(sample(moved, 9.5, now));
  s.onFrame({monitorImage(viewAt(-8)), 10.0, now});
  ASSERT_TRUE(s.waitIdle(60));
  const NavigationState st = s.onToolSample(sample(Mat4::Identity(), 10.0, NavClock::now()));
  EXPECT_TRUE(st.hasFlag("frame_or_patient_moved"));
  EXPECT_EQ(st.shot, 2);
  ASSERT_EQ(s.shotReports().size(), 3u);
}

TEST(NavigationSession, SuspectCostAgainstThisPatientsHistory) {
  const NavigationConfig c = config(); // absolute 0.35, margin >= 0.05, 4 MADs
  EXPECT_FALSE(registrationCostSuspect(0.30, {}, c));
  EXPECT_TRUE(registrationCostSuspect(0.40, {}, c));
  EXPECT_TRUE(registrationCostSuspect(std::nan(""), {}, c));
  const std::vector<double> good{0.10, 0.11, 0.12, 0.105};
  EXPECT_FALSE(registrationCostSuspect(0.15, good, c));
  std::string why;
  EXPECT_TRUE(registrationCostSuspect(0.25, good, c, &why)) << "fine in absolute terms, far above this patient's";
  EXPECT_NE(why.find("median"), std::string::npos);
  EXPECT_FALSE(registrationCostSuspect(0.25, {0.10}, c)) << "one earlier result is no history";
}

TEST(NavigationSession, WarmThreadsAndFusionOptionsChecked) {
  EXPECT_EQ(resolvedWarmThreads(1), 1);
  EXPECT_EQ(resolvedWarmThreads(2), 2);
  EXPECT_EQ(resolvedWarmThreads(0), std::thread::hardware_concurrency() >= 3 ? 2 : 1);
  auto refused = [](NavigationConfig c, const std::string& what) {
    try {
      NavigationSession s(std::move(c), nullptr);
      ADD_FAILURE() << "accepted a bad " << what;
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what(); }
  };
  NavigationConfig c = config();
  c.warmThreads = 3;
  refused(c, "warm registration threads");
  c = config();
  c.fusedRegistrations = 0;
  refused(c, "fusedRegistrations");
}
