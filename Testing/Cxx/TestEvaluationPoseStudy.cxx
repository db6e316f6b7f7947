// The pose experiments' statistics (Evaluation/PoseStudy.h) on made-up inputs: the running
// statistics against their closed forms, and the subset trials on exact projections, where
// every subset's PnP pose is the true one.
#include "Evaluation/PoseStudy.h"
#include "Simulation/CaseScenario.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace mtfn;

TEST(EvaluationPoseStudy, RunningStatsMatchTheClosedForm) {
  RunningStats s;
  EXPECT_EQ(s.mean(), 0);
  EXPECT_EQ(s.sd(), 0);
  s.add(3.5);
  EXPECT_DOUBLE_EQ(s.mean(), 3.5);
  EXPECT_EQ(s.sd(), 0) << "one value has no spread";
  RunningStats t;
  for (double x : {2, 4, 4, 4, 5, 5, 7, 9}) t.add(x);
  EXPECT_EQ(t.n, 8);
  EXPECT_DOUBLE_EQ(t.mean(), 5.0);
  EXPECT_NEAR(t.sd(), std::sqrt(32.0 / 7.0), 1e-12); // sum of squared deviations 32, n - 1 = 7
  RunningStats c;
  for (int i = 0; i < 5; ++i) c.add(1e3 + 0.25);
  EXPECT_NEAR(c.sd(), 0, 1e-6) << "a constant series";
}

TEST(EvaluationPoseStudy, GroupsAreThePapers) {
  const std::vector<FiducialCountGroup> g = fiducialCountGroups();
  ASSERT_EQ(g.size(), 9u);
  EXPECT_EQ(g.front().name, "19-17");
  EXPECT_EQ(g.front().lo, 17);
  EXPECT_EQ(g.front().hi, 19);
  EXPECT_TRUE(g.back().flat);
  EXPECT_EQ(g.back().hi, 4);
}

TEST(EvaluationPoseStudy, ExactProjectionsGiveZeroPoseError) {
  const FrameDefinition frame = test::bundledFrame();
  const CArmCamera cam(1017, 1017, 1000, Vec2(0.29, 0.29));
  CaseScenario sc;
  sc.primaryDeg = 10;
  sc.secondaryDeg = -5;
  const Mat4 FGToSource = makeCasePoses(sc, Vec3(0, 0, 0)).FGToSource;
  std::vector<int> ids;
  std::vector<Vec2> uv;
  for (const Fiducial& f : frame.fiducials) {
    ids.push_back(f.id);
    uv.push_back(cam.project(FGToSource, f.center));
  }
  std::vector<FiducialCountGroup> groups = fiducialCountGroups();
  std::mt19937_64 rng(5);
  const int trials = 6;
  addFiducialSubsetTrials(ids, uv, frame, cam, FGToSource, trials, rng, groups);
  for (const FiducialCountGroup& g : groups) {
    EXPECT_EQ(g.rotationDeg.n + g.failures.n, trials) << g.name;
    EXPECT_GT(g.rotationDeg.n, 0) << g.name;
    EXPECT_LT(g.rotationDeg.mean(), 1e-6) << g.name;
    EXPECT_LT(g.translationMm.mean(), 1e-6) << g.name;
    EXPECT_LT(g.reprojectionPx.mean(), 1e-6) << g.name;
  }

  // Five matched fiducials: the larger groups have no subset to draw.
  std::vector<FiducialCountGroup> few = fiducialCountGroups();
  addFiducialSubsetTrials({ids.begin(), ids.begin() + 5}, {uv.begin(), uv.begin() + 5}, frame, cam, FGToSource, trials,
                          rng, few);
  EXPECT_EQ(few[0].rotationDeg.n + few[0].failures.n, 0) << "19-17 of 5";
  EXPECT_EQ(few[5].rotationDeg.n + few[5].failures.n, trials) << "5 of 5";
}
