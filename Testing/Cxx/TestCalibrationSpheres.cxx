// Sphere centroids from generated CTs and their order-free identification: accuracy
// against the analytic sphere centres, a CT in an arbitrary pose, aluminium vs acetal.
#include "Calibration/PointMatching.h"
#include "Calibration/SphereExtraction.h"
#include "Core/Error.h"
#include "TestCalibrationSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace mtfn;
using test::moved;

namespace {

double worstCentroidError(const SphereIdentification& id, const std::vector<DefinitionSphere>& truthInCT) {
  double worst = 0;
  for (size_t d = 0; d < truthInCT.size(); ++d)
    worst = std::max(worst, (id.centroidOfDefinition[d] - truthInCT[d].center).norm());
  return worst;
}

/// The id of every extracted sphere must be that of the nearest true sphere.
void expectIdsCorrect(const SphereIdentification& id, const std::vector<DefinitionSphere>& truthInCT) {
  ASSERT_EQ(id.ids.size(), id.extraction.spheres.size());
  for (size_t k = 0; k < id.ids.size(); ++k) {
    const Vec3 c = id.extraction.spheres[k].centerMm;
    auto nearest = std::min_element(truthInCT.begin(), truthInCT.end(), [&](const auto& a, const auto& b) {
      return (a.center - c).norm() < (b.center - c).norm();
    });
    EXPECT_EQ(id.ids[k], nearest->id) << "extracted sphere " << k;
  }
}

} // namespace

TEST(CalibrationSpheres, FrameFiducialsInTheDesignPose) {
  const FrameDefinition frame = test::projectFrame();
  const VolumeF ct = generateFramePhantom(frame, test::cubeGrid(0.5, 130, Mat3::Identity(), 62));
  const auto def = frameSpheres(frame);
  const SphereIdentification id = identifySpheres(ct, def, sphereOptionsFor(frame.fiducialHU, 4.0));
  EXPECT_EQ(id.extraction.spheres.size(), 19u) << id.extraction.summary();
  EXPECT_TRUE(id.missingIds.empty());
  EXPECT_LT(worstCentroidError(id, def), 0.1) << id.extraction.summary();
  expectIdsCorrect(id, def);
  EXPECT_LT((id.definitionToCT - Mat4::Identity()).norm(), 1e-2);
  // The threshold is half-way between the aluminium's level and a lower material's.
  EXPECT_NEAR(id.extraction.targetLevelHU, 2200, 5);
  EXPECT_LT(id.extraction.backgroundLevelHU, sphereOptionsFor(2200, 4).expectedLowHU);
  EXPECT_NEAR(id.extraction.thresholdHU, 0.5 * (id.extraction.targetLevelHU + id.extraction.backgroundLevelHU), 1e-9);
  // Every accepted component is within 40% of the nominal volume.
  for (const auto& s : id.extraction.spheres) EXPECT_NEAR(s.volumeMm3 / (4.0 / 3 * M_PI * 8), 1.0, 0.4);
}

// The CT in an arbitrary pose: the physical frame moved by a known T (so T_FG^CT = T) and a
// voxel lattice with its own rotated direction. The definition, in its design frame,
// must be found with T and every centroid within 0.1 mm of the true centre.
TEST(CalibrationSpheres, FrameInARotatedPoseAndRotatedLattice) {
  const FrameDefinition frame = test::projectFrame();
  const Mat4 T = makeRigid(rotationFromEulerXYZ(Vec3(0.14, -0.09, 0.44)), Vec3(7.0, -4.2, 3.1));
  const FrameDefinition physical = moved(frame, T);
  const Mat3 lattice = rotationFromEulerXYZ(Vec3(-0.2, 0.1, 0.35));
  const VolumeF ct = generateFramePhantom(physical, test::cubeGrid(0.6, 150, lattice, 110));
  const SphereIdentification id = identifySpheres(ct, frameSpheres(frame), sphereOptionsFor(frame.fiducialHU, 4.0));
  const auto truth = frameSpheres(physical);
  EXPECT_EQ(id.extraction.spheres.size(), 19u) << id.extraction.summary();
  EXPECT_LT(worstCentroidError(id, truth), 0.1);
  expectIdsCorrect(id, truth);
  EXPECT_LT(rotationAngle(id.definitionToCT.topLeftCorner<3, 3>().transpose() * T.topLeftCorner<3, 3>()), 1e-3);
  EXPECT_LT((id.definitionToCT.topRightCorner<3, 1>() - T.topRightCorner<3, 1>()).norm(), 0.05);
  EXPECT_LT(id.rmsMm, 0.1);
}

// The calibration CT holds both materials: the 13 acetal spheres (340 HU) must come out
// without any aluminium fiducial (2200 HU), and the 19 fiducials without any acetal sphere.
TEST(CalibrationSpheres, AluminiumAndAcetalAreSeparated) {
  const FrameDefinition frame = test::projectFrame();
  const PyramidDefinition pyramid = test::projectPyramid();
  const Mat4 T = makeRigid(rotationFromEulerXYZ(Vec3(0.05, 0.08, -0.6)), Vec3(-3, 5, 2));
  const FrameDefinition f = moved(frame, T);
  const PyramidDefinition p = moved(pyramid, T);
  const VolumeF ct = generatePyramidPhantom(p, &f, test::cubeGrid(0.5, 150, Mat3::Identity(), 120));

  const SphereIdentification acetal =
      identifySpheres(ct, pyramidSpheres(pyramid), sphereOptionsFor(pyramid.sphereHU, 8.0));
  EXPECT_EQ(acetal.extraction.spheres.size(), 13u) << acetal.extraction.summary();
  EXPECT_GT(acetal.extraction.rejectedPeak + acetal.extraction.rejectedVolume,
            0); // the Al spheres were there to reject
  for (const auto& s : acetal.extraction.spheres) EXPECT_LE(s.peakHU, 400);
  EXPECT_LT(worstCentroidError(acetal, pyramidSpheres(p)), 0.1);
  expectIdsCorrect(acetal, pyramidSpheres(p));
  EXPECT_NEAR(acetal.extraction.targetLevelHU, 340, 5);

  const SphereIdentification al = identifySpheres(ct, frameSpheres(frame), sphereOptionsFor(frame.fiducialHU, 4.0));
  EXPECT_EQ(al.extraction.spheres.size(), 19u) << al.extraction.summary();
  for (const auto& s : al.extraction.spheres) EXPECT_GT(s.peakHU, 2000);
  EXPECT_LT(worstCentroidError(al, frameSpheres(f)), 0.1);
  expectIdsCorrect(al, frameSpheres(f));
  // Both registrations find the same pose T.
  EXPECT_LT((al.definitionToCT - T).norm(), 0.02);
  EXPECT_LT((acetal.definitionToCT - T).norm(), 0.02);
}

TEST(CalibrationSpheres, ExtractionRefusalsAndOverrides) {
  const FrameDefinition frame = test::projectFrame();
  const VolumeF ct = generateFramePhantom(frame, test::cubeGrid(0.8, 130, Mat3::Identity(), 62));
  SphereExtractionOptions o = sphereOptionsFor(frame.fiducialHU, 4.0);
  // No voxel in the expected window: a clear processing error.
  SphereExtractionOptions none = o;
  none.expectedLowHU = 5000;
  none.expectedHighHU = 6000;
  EXPECT_THROW(extractSpheres(ct, none), ProcessingError);
  // Nonsense options are input errors.
  SphereExtractionOptions bad = o;
  bad.expectedHighHU = bad.expectedLowHU - 1;
  EXPECT_THROW(extractSpheres(ct, bad), InputError);
  bad = o;
  bad.nominalDiameterMm = 0;
  EXPECT_THROW(extractSpheres(ct, bad), InputError);
  // A caller-imposed threshold is used as given.
  SphereExtractionOptions fixed = o;
  fixed.thresholdHU = 1000;
  const SphereExtractionResult r = extractSpheres(ct, fixed);
  EXPECT_EQ(r.thresholdHU, 1000);
  EXPECT_EQ(r.spheres.size(), 19u) << r.summary();
  // Spheres of the wrong size are gated out by volume: looking for 8 mm spheres finds none.
  SphereExtractionOptions big = o;
  big.nominalDiameterMm = 8;
  EXPECT_TRUE(extractSpheres(ct, big).spheres.empty());
  // A sphere cut by the grid border is not used, even when most of it is inside (so that
  // the volume gate alone would pass it): its centroid would be biased.
  const VolumeF& cut = ct;
  const int x0 = static_cast<int>(std::floor(cut.continuousIndex(frame.fiducials[0].center).x() - 1.5)); // 1.2 mm off
  VolumeF cropped({cut.size[0] - x0, cut.size[1], cut.size[2]}, cut.spacing, cut.physicalPoint(Vec3(x0, 0, 0)),
                  cut.direction);
  for (int k = 0; k < cropped.size[2]; ++k)
    for (int j = 0; j < cropped.size[1]; ++j)
      for (int i = 0; i < cropped.size[0]; ++i) cropped.at(i, j, k) = cut.at(i + x0, j, k);
  const SphereExtractionResult rc = extractSpheres(cropped, o);
  EXPECT_GE(rc.rejectedBorder, 1) << rc.summary();
  for (const auto& s : rc.spheres) EXPECT_GT((s.centerMm - frame.fiducials[0].center).norm(), 2.0);
}

TEST(CalibrationSpheres, MatchingIgnoresOrderExtrasAndMissingPoints) {
  const auto def = pyramidSpheres(test::projectPyramid());
  std::vector<Vec3> d;
  for (const auto& s : def) d.push_back(s.center);
  const Mat4 T = makeRigid(rotationFromEulerXYZ(Vec3(2.0, -1.0, 0.5)), Vec3(100, -50, 300));
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.15);
  std::uniform_real_distribution<double> far(-80, 80);
  std::vector<Vec3> measured;
  std::vector<int> truth; // definition index of each measured point, -1 for a spurious one
  for (size_t k = 0; k < d.size(); ++k) {
    if (k == 4 || k == 9) continue; // two spheres not found
    measured.push_back(transformPoint(T, d[k]) + Vec3(noise(rng), noise(rng), noise(rng)));
    truth.push_back(static_cast<int>(k));
  }
  for (int e = 0; e < 4; ++e) { // spurious components
    measured.push_back(transformPoint(T, Vec3(far(rng), far(rng), far(rng))));
    truth.push_back(-1);
  }
  std::vector<size_t> order(measured.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Vec3> shuffled;
  std::vector<int> shuffledTruth;
  for (size_t k : order) {
    shuffled.push_back(measured[k]);
    shuffledTruth.push_back(truth[k]);
  }
  const PointMatchResult m = matchPointSets(shuffled, d);
  EXPECT_EQ(m.matched, 11);
  EXPECT_LT(m.rmsMm, 0.4);
  EXPECT_LT(rotationAngle(m.definitionToMeasured.topLeftCorner<3, 3>().transpose() * T.topLeftCorner<3, 3>()), 0.01);
  for (const Vec3& x : d) EXPECT_LT((transformPoint(m.definitionToMeasured, x) - transformPoint(T, x)).norm(), 0.3);
  for (size_t k = 0; k < shuffled.size(); ++k) {
    if (shuffledTruth[k] >= 0) {
      EXPECT_EQ(m.definitionOfMeasured[k], shuffledTruth[k]) << k;
    } else {
      // A spurious point may only be taken if it happens to sit on a missing sphere.
      EXPECT_TRUE(m.definitionOfMeasured[k] == -1 || m.definitionOfMeasured[k] == 4 || m.definitionOfMeasured[k] == 9);
    }
  }
  EXPECT_EQ(m.measuredOfDefinition[4], -1);

  // Too few points for the definition.
  PointMatchOptions all;
  all.minMatched = 13;
  EXPECT_THROW(matchPointSets(shuffled, d, all), ProcessingError);
  EXPECT_THROW(matchPointSets({shuffled[0], shuffled[1], shuffled[2]}, d), ProcessingError);
}

TEST(CalibrationSpheres, MatchingRefusesASymmetricDefinition) {
  // Four corners of a square and its apex: a 90-degree turn maps it onto itself.
  const std::vector<Vec3> square{{-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, {0, 0, 25}};
  const Mat4 T = makeRigid(rotationFromEulerXYZ(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  std::vector<Vec3> measured;
  for (const Vec3& p : square) measured.push_back(transformPoint(T, p));
  try {
    matchPointSets(measured, square);
    FAIL() << "an ambiguous match was accepted";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos) << e.what();
  }
}
