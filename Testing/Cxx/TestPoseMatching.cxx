// 2D<->3D fiducial correspondence (Docs/Algorithms.md oracle 3.a): noisy, permuted, incomplete
// detections with spurious blobs, from a perturbed prior and with no prior at all.
#include "Pose/FiducialMatcher.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

namespace {

/// Counts of correct and wrong labels of a match against the synthetic truth.
struct Score {
  int correct = 0, wrong = 0;
};
int genuine(const test::SyntheticDetections& s) {
  return static_cast<int>(std::count_if(s.truthId.begin(), s.truthId.end(), [](int id) { return id >= 0; }));
}
Score score(const FiducialMatch& m, const test::SyntheticDetections& s, const FrameDefinition& f) {
  Score sc;
  for (size_t n = 0; n < m.size(); ++n)
    (s.truthId[m.detection[n]] == f.fiducials[m.fiducial[n]].id ? sc.correct : sc.wrong)++;
  return sc;
}

/// 1000 random views, 0.3 px noise, 2 fiducials dropped, 2 spurious blobs: every label
/// right and none missed, from a prior 10 deg / 20 mm off (about the frame) or no prior.
void expectAllLabelsCorrect(std::uint64_t seed, bool withPrior) {
  std::mt19937_64 rng(seed);
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  int wrong = 0, missed = 0;
  for (int t = 0; t < 1000; ++t) {
    const Mat4 T = test::randomView(rng);
    const auto s = test::syntheticDetections(rng, f, cam, T, 0.3, 2, 2);
    const FiducialMatch m = withPrior ? matchFiducials(s.detections, f, cam, T * test::perturbation(rng, 10, 20))
                                      : matchFiducialsWithoutPrior(s.detections, f, cam);
    const Score sc = score(m, s, f);
    wrong += sc.wrong;
    missed += genuine(s) - sc.correct;
    if (sc.wrong || sc.correct != genuine(s))
      std::cout << "trial " << t << ": " << sc.correct << " correct, " << sc.wrong << " wrong of " << genuine(s)
                << "\n";
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(missed, 0);
}

} // namespace

TEST(Matching, AllLabelsCorrectFromAPerturbedPrior) { expectAllLabelsCorrect(11, true); }

TEST(Matching, AllLabelsCorrectWithoutPrior) { expectAllLabelsCorrect(12, false); }

TEST(Matching, ReportsAMirroredImage) {
  std::mt19937_64 rng(13);
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  for (int t = 0; t < 20; ++t) {
    auto s = test::syntheticDetections(rng, f, cam, test::randomView(rng), 0.3, 0, 0);
    for (auto& d : s.detections) d.uv.x() = cam.width() - 1 - d.uv.x();
    const FiducialMatch m = matchFiducialsWithoutPrior(s.detections, f, cam);
    EXPECT_TRUE(m.mirrored);
    EXPECT_EQ(m.size(), 0u);
  }
}

TEST(Matching, NothingConsistentGivesNoPairs) {
  std::mt19937_64 rng(14);
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  const auto s = test::syntheticDetections(rng, f, cam, test::randomView(rng), 0.3, 19, 3); // spurious only
  EXPECT_LT(matchFiducialsWithoutPrior(s.detections, f, cam).size(), 4u);
}
