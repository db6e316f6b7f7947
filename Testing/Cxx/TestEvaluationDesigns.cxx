// The registration experiments' designs (Evaluation/StudyDesigns.h): case counts, grids,
// reference cases and the drawn parameters' ranges, written out from the stated designs.
#include "Core/Error.h"
#include "Evaluation/StudyDesigns.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace mtfn;

namespace {

StudyDesign design() {
  StudyDesign d;
  d.base.ct = "phantom";
  d.base.scenario.seed = 11;
  d.base.scenario.sod = 600;
  return d;
}

int references(const std::vector<StudyCase>& cases) {
  int n = 0;
  for (const StudyCase& c : cases) n += c.reference;
  return n;
}

} // namespace

TEST(EvaluationDesigns, GridIncludesItsEndsAndNamesTheOption) {
  EXPECT_EQ(designGrid({0, 10, 2.5}, "--range"), (std::vector<double>{0, 2.5, 5, 7.5, 10}));
  EXPECT_EQ(designGrid({-0.3, 0.3, 0.1}, "--range").size(), 7u) << "HI within rounding";
  for (const std::vector<double>& bad :
       {std::vector<double>{10, 0, 5}, {0, 10, 0}, {0, 10}, {0, NAN, 1}, {0, 1e6, 1}}) {
    try {
      designGrid(bad, "--range");
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) { EXPECT_EQ(std::string(e.what()).rfind("--range", 0), 0u) << e.what(); }
  }
}

TEST(EvaluationDesigns, AnglesSweepBothAxesWithTheAPReference) {
  const std::vector<StudyCase> quick = angleCases(design());
  ASSERT_EQ(quick.size(), 10u); // -30..30 step 15, two sweeps, one seed
  EXPECT_EQ(references(quick), 1);
  for (const StudyCase& c : quick) {
    EXPECT_EQ(c.experiment == "lao-rao" ? c.scenario.secondaryDeg : c.scenario.primaryDeg, 0.0);
    EXPECT_EQ(c.ct, "phantom");
    if (c.reference) {
      EXPECT_EQ(c.experiment, "lao-rao");
      EXPECT_EQ(c.scenario.primaryDeg, 0.0);
      EXPECT_EQ(c.scenario.seed, 11u);
    }
  }
  StudyDesign full = design();
  full.full = true;
  EXPECT_EQ(angleCases(full).size(), 13u * 2 * 4);
  full.axis = "cra-cau";
  EXPECT_EQ(angleCases(full).size(), 13u * 4);
  full.axis = "sideways";
  EXPECT_THROW(angleCases(full), InputError);
}

TEST(EvaluationDesigns, SidReferenceIsNearestTheMiddle) {
  const std::vector<StudyCase> cases = sidCases(design()); // 900, 1050, 1200
  ASSERT_EQ(cases.size(), 3u);
  EXPECT_EQ(references(cases), 1);
  for (const StudyCase& c : cases)
    if (c.reference) { EXPECT_EQ(c.sid, 1050); }
  StudyDesign d = design();
  d.range = {500, 800, 100};
  EXPECT_THROW(sidCases(d), InputError) << "an SID at or below the SOD";
}

TEST(EvaluationDesigns, MovementsStayWithinTheirExtentAndAreReproducible) {
  StudyDesign d = design();
  d.count = 40;
  const std::vector<StudyCase> cases = movementCases(d);
  ASSERT_EQ(cases.size(), 41u);
  EXPECT_EQ(cases[0].experiment, "movement-reference");
  EXPECT_TRUE(cases[0].reference);
  EXPECT_EQ(references(cases), 1);
  for (size_t i = 1; i < cases.size(); ++i) {
    const CaseScenario& s = cases[i].scenario;
    EXPECT_LE(std::abs(s.patientShift.x()), 15.0 + 1e-9);
    EXPECT_EQ(s.patientShift.y(), 0.0);
    EXPECT_LE(std::abs(s.patientShift.z()), 25.0 + 1e-9);
    // The Euler angles (rounded to 0.01 deg) of a rotation of at most 5 deg.
    EXPECT_LE(rotationAngle(rotationFromEulerXYZ(s.patientRotationDeg * M_PI / 180)) * 180 / M_PI, 5.0 + 0.02);
    EXPECT_TRUE(cases[i].initBeforeMovement);
    EXPECT_EQ(s.seed, 11u + i);
    EXPECT_EQ(s.patientShift.x(), std::round(s.patientShift.x() * 100) / 100);
  }
  const std::vector<StudyCase> again = movementCases(d);
  for (size_t i = 0; i < cases.size(); ++i) EXPECT_EQ(again[i].key(), cases[i].key());
  d.initFrom = "sideways";
  EXPECT_THROW(movementCases(d), InputError);
}

TEST(EvaluationDesigns, CaptureRangeLevelsAreEvenlySpaced) {
  const std::vector<StudyCase> cases = captureCases(design()); // 6 levels of 0..20 mm, 0..10 deg
  ASSERT_EQ(cases.size(), 6u);
  for (size_t l = 0; l < cases.size(); ++l) {
    EXPECT_DOUBLE_EQ(cases[l].scenario.initErrorMm, 4.0 * l);
    EXPECT_DOUBLE_EQ(cases[l].scenario.initErrorDeg, 2.0 * l);
    EXPECT_EQ(cases[l].reference, l == 0);
  }
}

TEST(EvaluationDesigns, DeepFluoroDrawsWithinItsRanges) {
  StudyDesign d = design();
  d.count = 50;
  const std::vector<StudyCase> cases = deepFluoroCases(d);
  ASSERT_EQ(cases.size(), 50u);
  EXPECT_TRUE(cases[0].reference);
  EXPECT_EQ(references(cases), 1);
  for (const StudyCase& c : cases) {
    EXPECT_LE(std::abs(c.scenario.primaryDeg), 25.0);
    EXPECT_LE(std::abs(c.scenario.secondaryDeg), 25.0);
    EXPECT_GE(c.sid, 900);
    EXPECT_LE(c.sid, 1250);
    EXPECT_EQ(c.sid, std::round(c.sid));
    EXPECT_FALSE(c.frame);
  }
  d.sidRange = {500, 1000};
  EXPECT_THROW(deepFluoroCases(d), InputError) << "an SID range reaching below the SOD";
}
