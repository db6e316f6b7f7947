// Tracker-to-frame calibration on a synthetic experiment with a known TrackerToFG: the
// CT of the pyramid on the frame in an arbitrary pose, the pyramid placed slightly off its
// nominal position, stylus points with 0.2 mm noise; the distance check; dwells.
#include "Calibration/DwellDetection.h"
#include "Calibration/TrackerCalibration.h"
#include "Core/Error.h"
#include "TestCalibrationSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace mtfn;
using test::moved;

namespace {

/// One CT shared by the tests of this file (generating it takes about a second).
struct Experiment {
  FrameDefinition frame = test::projectFrame();
  PyramidDefinition pyramid = test::projectPyramid();
  Mat4 fgToCT = makeRigid(rotationFromEulerXYZ(Vec3(0.1, -0.05, 0.7)), Vec3(12, -8, 5));
  // Where the physical pyramid stands on the frame: 1.5 deg and ~1.5 mm off nominal.
  Mat4 placement = makeRigid(rotationFromEulerXYZ(Vec3(0, 0, 0.026)), Vec3(1.2, -0.8, 0.3));
  Mat4 trackerToFG = makeRigid(rotationFromEulerXYZ(Vec3(-0.4, 0.3, 2.2)), Vec3(-150, 80, -250));
  VolumeF ct;
  std::vector<Vec3> trueSpheresFG; // ascending id
  Experiment() {
    const PyramidDefinition placed = moved(pyramid, placement);
    const FrameDefinition physicalFrame = moved(frame, fgToCT);
    ct = generatePyramidPhantom(moved(placed, fgToCT), &physicalFrame, test::cubeGrid(0.6, 150, Mat3::Identity(), 120));
    std::vector<PyramidDefinition::Sphere> s = placed.spheres;
    std::sort(s.begin(), s.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    for (const auto& x : s) trueSpheresFG.push_back(x.center);
  }
  std::vector<Vec3> stylusPoints(double sigma, unsigned seed) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0, sigma);
    std::vector<Vec3> p;
    const Mat4 fgToTracker = invertRigid(trackerToFG);
    for (const Vec3& x : trueSpheresFG) p.push_back(transformPoint(fgToTracker, x) + Vec3(n(rng), n(rng), n(rng)));
    return p;
  }
};

const Experiment& experiment() {
  static const Experiment e;
  return e;
}

} // namespace

TEST(CalibrationTracker, SpheresInFGComeFromTheCT) {
  const Experiment& e = experiment();
  const PyramidInFG p = locatePyramidInFG(e.ct, e.frame, e.pyramid);
  EXPECT_EQ(p.fiducials.extraction.spheres.size(), 19u) << p.fiducials.extraction.summary();
  EXPECT_LT((p.ctToFG - invertRigid(e.fgToCT)).norm(), 0.02);
  ASSERT_EQ(p.ids.size(), 13u);
  for (size_t k = 0; k < 13; ++k) {
    EXPECT_EQ(p.ids[k], static_cast<int>(k) + 1);
    ASSERT_TRUE(p.found[k]);
    // The real placement (1.5 mm off nominal) is measured, to within 0.1 mm.
    EXPECT_LT((p.centersFG[k] - e.trueSpheresFG[k]).norm(), 0.1) << "sphere " << p.ids[k];
  }
}

TEST(CalibrationTracker, RecoversAKnownTrackerToFG) {
  const Experiment& e = experiment();
  const PyramidInFG p = locatePyramidInFG(e.ct, e.frame, e.pyramid);
  const double sigma = 0.2;
  std::vector<Vec3> mt, fg;
  std::vector<int> ids;
  pairWithSpheres(e.stylusPoints(sigma, 21), p, mt, fg, ids);
  ASSERT_EQ(ids.size(), 13u);
  const TrackerCalibrationResult r = calibrateTracker(mt, fg, ids);
  EXPECT_TRUE(r.flags.empty());
  EXPECT_TRUE(isRigid(r.trackerToFG, 1e-9));
  // Expected FRE: sqrt((1 - 2/13) * 3 * (0.2^2 + CT error^2)) ~ 0.32 mm; one realisation
  // of a 33-degree-of-freedom chi distribution is within +-3 SD (12% each) of it.
  EXPECT_GT(r.fit.freMm, 0.2);
  EXPECT_LT(r.fit.freMm, 0.45);
  EXPECT_GT(r.fit.treLeaveOneOutRmsMm, r.fit.freMm); // points outside the fit are predicted worse
  EXPECT_EQ(r.fit.treLeaveOneOutMm.size(), 13u);
  // The recovered transform against the truth: rotation and the error at the spheres and at
  // a needle target 100 mm above the pyramid (TRE ~ sigma sqrt(3/N) near the centroid).
  EXPECT_LT(rotationAngle(r.trackerToFG.topLeftCorner<3, 3>().transpose() * e.trackerToFG.topLeftCorner<3, 3>()),
            0.5 * M_PI / 180);
  const Mat4 fgToTracker = invertRigid(e.trackerToFG);
  for (const Vec3& x : e.trueSpheresFG) {
    const Vec3 m = transformPoint(fgToTracker, x);
    EXPECT_LT((transformPoint(r.trackerToFG, m) - x).norm(), 0.4);
  }
  const Vec3 target = transformPoint(fgToTracker, Vec3(0, 0, 180));
  EXPECT_LT((transformPoint(r.trackerToFG, target) - Vec3(0, 0, 180)).norm(), 0.8);
  EXPECT_NEAR(r.fit.scale, 1.0, 0.01);
}

TEST(CalibrationTracker, DistanceCheckNamesTheWrongSphere) {
  const Experiment& e = experiment();
  const PyramidInFG p = locatePyramidInFG(e.ct, e.frame, e.pyramid);
  std::vector<Vec3> pts = e.stylusPoints(0.2, 22);
  std::vector<Vec3> mt, fg;
  std::vector<int> ids;
  auto message = [&](const std::vector<Vec3>& stylus) {
    pairWithSpheres(stylus, p, mt, fg, ids);
    try {
      calibrateTracker(mt, fg, ids);
    } catch (const ProcessingError& x) { return std::string(x.what()); }
    return std::string("(accepted)");
  };
  // Spheres 4 and 5 digitised in the wrong order.
  std::vector<Vec3> swapped = pts;
  std::swap(swapped[3], swapped[4]);
  std::string m = message(swapped);
  EXPECT_NE(m.find("spheres "), std::string::npos) << m;
  EXPECT_NE(m.find("4 (median"), std::string::npos) << m;
  EXPECT_NE(m.find("5 (median"), std::string::npos) << m;
  EXPECT_NE(m.find("look wrong"), std::string::npos) << m;
  // Sphere 9 touched 4 mm off its divot.
  std::vector<Vec3> off = pts;
  off[8] += Vec3(0, 4, 0);
  m = message(off);
  EXPECT_NE(m.find("sphere 9 ("), std::string::npos) << m;
  EXPECT_NE(m.find("looks wrong"), std::string::npos) << m;
  // The noisy but correct points pass, and the check reports its largest disagreement.
  pairWithSpheres(pts, p, mt, fg, ids);
  const DistanceCheck c = checkDistanceConsistency(mt, fg, ids);
  EXPECT_LT(c.maxDisagreementMm, 1.5);
  for (double d : c.medianDisagreementMm) EXPECT_LT(d, 0.5);
  // Counts must agree with the pyramid.
  pts.pop_back();
  EXPECT_THROW(pairWithSpheres(pts, p, mt, fg, ids), InputError);
}

TEST(CalibrationTracker, DwellsFromATrackedRecording) {
  const Experiment& e = experiment();
  const PyramidInFG p = locatePyramidInFG(e.ct, e.frame, e.pyramid);
  const std::vector<Vec3> truthMT = e.stylusPoints(0.0, 0);
  const Vec3 tip(0.5, -1.0, 152.0);
  for (bool leadIn : {false, true}) {
    const PlusSequence seq = test::dwellRecording(truthMT, tip, 0.15, 31, leadIn);
    std::vector<double> times;
    int skipped = 0;
    const std::vector<Mat4> poses = seq.validPoses("StylusToTracker", &times, &skipped);
    EXPECT_GT(skipped, 0);
    const std::vector<Dwell> dwells = findDwells(times, tipPositions(poses, tip));
    ASSERT_EQ(dwells.size(), leadIn ? 14u : 13u);
    std::vector<int> ignored;
    const std::vector<Vec3> pts = dwellsForSpheres(dwells, p, &ignored);
    ASSERT_EQ(pts.size(), 13u);
    EXPECT_EQ(ignored, leadIn ? std::vector<int>{0} : std::vector<int>{});
    for (size_t k = 0; k < 13; ++k) EXPECT_LT((pts[k] - truthMT[k]).norm(), 0.1) << "sphere " << k + 1;
    std::vector<Vec3> mt, fg;
    std::vector<int> ids;
    pairWithSpheres(pts, p, mt, fg, ids);
    const TrackerCalibrationResult r = calibrateTracker(mt, fg, ids);
    EXPECT_LT(r.fit.freMm, 0.2);
    const Mat3 dR = (r.trackerToFG - e.trackerToFG).topLeftCorner(3, 3);
    EXPECT_LT(dR.norm(), 2e-3);
  }
  // Too few dwells: a clear error.
  const PlusSequence few = test::dwellRecording({truthMT.begin(), truthMT.begin() + 5}, tip, 0.15, 32);
  std::vector<double> times;
  const std::vector<Mat4> poses = few.validPoses("StylusToTracker", &times);
  EXPECT_THROW(dwellsForSpheres(findDwells(times, tipPositions(poses, tip)), p), ProcessingError);
}

TEST(CalibrationTracker, DwellDetectionRules) {
  // Still, then moving at 20 mm/s, then still: two dwells with their mean positions.
  std::vector<double> t;
  std::vector<Vec3> x;
  for (int k = 0; k < 60; ++k) {
    t.push_back(k * 0.05);
    x.push_back(Vec3(0, 0, 0));
  }
  for (int k = 1; k <= 40; ++k) {
    t.push_back(3 + k * 0.05);
    x.push_back(Vec3(k * 1.0, 0, 0));
  }
  for (int k = 1; k <= 30; ++k) {
    t.push_back(5 + k * 0.05);
    x.push_back(Vec3(40, 0, 0));
  }
  std::vector<Dwell> d = findDwells(t, x);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_LT(d[0].positionMm.norm(), 1e-9);
  EXPECT_LT((d[1].positionMm - Vec3(40, 0, 0)).norm(), 1e-9);
  EXPECT_LE(d[0].startS, 0.0);
  EXPECT_GE(d[0].endS, 2.5);
  // A pause shorter than the minimum duration is not a dwell.
  DwellOptions longer;
  longer.minDurationS = 2.0;
  EXPECT_EQ(findDwells(t, x, longer).size(), 1u);
  // Bad input.
  EXPECT_THROW(findDwells({0, 1}, {Vec3::Zero()}), InputError);
  EXPECT_THROW(findDwells({1, 0.5}, {Vec3::Zero(), Vec3::Zero()}), InputError);
}
