// The registration's stages on their own (Registration/RegistrationStages.h), each against
// an oracle: the fine stage started at the truth stays there; the coarse stage from a known
// offset reduces the error; the translation search finds the shift of a shifted start; and
// registerFluoroToCT is exactly the composition of the stages' entry points.
#include "Core/Error.h"
#include "Registration/FluoroCTRegistration.h"
#include "Registration/RegistrationStages.h"
#include "TestRegistrationSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <iostream>

namespace mtfn {
namespace {

const test::SmallTorso& torso() {
  static const test::SmallTorso t;
  return t;
}

RegistrationLevel coarseLevel(const cv::Mat& fixed, const FluoroCTRegistrationOptions& o = {}) {
  return RegistrationLevel(fixed, torso().vols, o.coarseLevel, o.coarseRadius, o.coarseWeighting, o.mask, 1);
}
RegistrationLevel fineLevel(const cv::Mat& fixed, const FluoroCTRegistrationOptions& o = {}) {
  return RegistrationLevel(fixed, torso().vols, o.fineLevel, o.fineRadius, o.fineWeighting, o.mask, 0);
}

// Started at the truth, BOBYQA stays within what the noise moves the optimum (12.a's
// successes end ~0.3 mm mPD off on this coarse CT): well below a level-4 pixel (4.6 mm).
// Its start cost is the stage's cost at the truth, evaluated on its own.
TEST(RegistrationStages, FineStageFromTheTruthStaysNearIt) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(21);
  const FluoroCTRegistrationOptions o;
  const FineStageResult r = runFineStage(fineLevel(fixed), v.ct.center(), v.G, fineStageOptions(o));
  std::cout << "fine stage from the truth: mPD " << v.mpd(r.patientToSource) << " mm, cost " << r.startCost << " -> "
            << r.cost << ", " << r.evaluations << " evaluations (" << r.stop << ")\n";
  EXPECT_FALSE(r.cancelled);
  EXPECT_LT(v.mpd(r.patientToSource), 0.5);
  EXPECT_LE(r.cost, r.startCost);
  EXPECT_NEAR(r.startCost, registrationCostAt(fixed, v.vols, v.G, RegistrationStage::Fine, o), 1e-12);
  EXPECT_GT(r.evaluations, 13); // more than BOBYQA's initial model (2n + 1 points)
  EXPECT_LE(r.evaluations, o.fineMaxEvaluations);
}

// From a start 2 deg / 8.8 mm off (inside CMA-ES's box), the coarse stage alone brings the
// pose within the fine stage's reach: less than a third of the start's mPD and below the
// fine box (4 mm in-plane), at a lower cost than the start's.
TEST(RegistrationStages, CoarseStageFromAKnownOffsetReducesTheError) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(22);
  Vec6 d;
  d << 1.2 * M_PI / 180, -1.0 * M_PI / 180, 1.2 * M_PI / 180, 6, -5, 4;
  const Mat4 start = v.moved(d);
  const RegistrationLevel L = coarseLevel(fixed);
  cv::Mat drr;
  const double startCost = L.cost(start, drr, 1);
  const CoarseStageResult r =
      runCoarseStage(L, v.ct.center(), {{start, startCost}}, coarseStageOptions(FluoroCTRegistrationOptions{}));
  const double mpd0 = v.mpd(start), mpd = v.mpd(r.patientToSource);
  std::cout << "coarse stage: mPD " << mpd0 << " -> " << mpd << " mm, cost " << startCost << " -> " << r.cost << ", "
            << r.evaluations << " evaluations (" << r.stop << ")\n";
  ASSERT_TRUE(r.found);
  EXPECT_FALSE(r.cancelled);
  EXPECT_LT(mpd, mpd0 / 3);
  EXPECT_LT(mpd, 4.0);
  EXPECT_LT(r.cost, startCost);
  EXPECT_NEAR(r.cost, L.cost(r.patientToSource, drr, 1), 1e-12); // the cost belongs to the pose
}

// A start shifted in-plane by a whole number of grid steps (-10, +15 mm along Source x, y):
// the grid holds the truth, and the cheapest grid point is it (to rounding).
TEST(RegistrationStages, TranslationSearchFindsTheShiftOfAShiftedStart) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(23);
  Vec6 d = Vec6::Zero();
  d[3] = -10;
  d[4] = 15;
  const Mat4 start = v.moved(d);
  FluoroCTRegistrationOptions o;
  o.searchHalfWidthMm = Vec2(20, 20);
  const TranslationSearchResult r =
      runTranslationSearchStage(coarseLevel(fixed), v.ct.center(), start, translationSearchOptions(o));
  ASSERT_EQ(r.starts.size(), 3u);
  EXPECT_EQ(r.evaluations, 9 * 9);
  std::cout << "translation search: start mPD " << v.mpd(start) << " mm; best grid point mPD "
            << v.mpd(r.starts[0].patientToSource) << " mm\n";
  EXPECT_LT(v.mpd(r.starts[0].patientToSource), 1e-6);
  for (size_t k = 1; k < r.starts.size(); ++k) {
    EXPECT_LE(r.starts[k - 1].cost, r.starts[k].cost); // cheapest first
    const Vec3 a = r.starts[k].patientToSource.topRightCorner<3, 1>(),
               b = r.starts[0].patientToSource.topRightCorner<3, 1>();
    EXPECT_GE((a - b).norm(), o.searchMinSeparationMm - 1e-9); // distinct basins
  }
  // Bad options are refused before any work.
  TranslationSearchOptions bad = translationSearchOptions(o);
  bad.stepMm = 0;
  EXPECT_THROW(runTranslationSearchStage(coarseLevel(fixed), v.ct.center(), start, bad), InputError);
}

// registerFluoroToCT is the stages run in order: the same calls by hand give the same pose,
// costs and evaluation counts to the last bit (stage 0 on).
TEST(RegistrationStages, RegisterFluoroToCTIsTheCompositionOfTheStages) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(24);
  Vec6 d;
  d << 1 * M_PI / 180, 0.5 * M_PI / 180, -1 * M_PI / 180, 12, 4, 3;
  const Mat4 init = v.moved(d);
  FluoroCTRegistrationOptions o;
  o.searchHalfWidthMm = Vec2(10, 10);
  const FluoroCTRegistrationResult whole = registerFluoroToCT(fixed, v.vols, v.ct.center(), init, o);

  const RegistrationLevel coarse = coarseLevel(fixed, o);
  cv::Mat drr;
  const double initialCost = coarse.cost(init, drr, 0);
  const TranslationSearchResult s = runTranslationSearchStage(coarse, v.ct.center(), init, translationSearchOptions(o));
  const CoarseStageResult c = runCoarseStage(coarse, v.ct.center(), s.starts, coarseStageOptions(o));
  const Mat4 coarsePose = c.found && c.cost <= initialCost ? c.patientToSource : init;
  const FineStageResult f = runFineStage(fineLevel(fixed, o), v.ct.center(), coarsePose, fineStageOptions(o));

  EXPECT_EQ(whole.initialCost, initialCost);
  EXPECT_EQ(whole.searchEvaluations, s.evaluations);
  EXPECT_EQ(whole.coarseEvaluations, s.evaluations + c.evaluations);
  EXPECT_EQ(whole.coarsePatientToSource, coarsePose);
  EXPECT_EQ(whole.coarseStop, c.stop);
  EXPECT_EQ(whole.fineStartCost, f.startCost);
  EXPECT_EQ(whole.fineEvaluations, f.evaluations);
  EXPECT_EQ(whole.patientToSource, f.patientToSource);
  EXPECT_EQ(whole.cost, f.cost);
  EXPECT_LT(v.mpd(whole.patientToSource), 1.0);
}

} // namespace
} // namespace mtfn
