// Fluoroscopy simulator: noise statistics (Docs/Algorithms.md 7.f), poses of a case, and
// fiducial blobs where the truth projects the sphere centres.
#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "Simulation/FrameProjector.h"
#include "Simulation/TargetSampler.h"

#include <gtest/gtest.h>

using namespace mtfn;

namespace {

FrameDefinition bundledFrame() { return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json"); }

/// A small all-air CT far from the beam's interesting part: L == 0 with muAir = 0.
VolumeF airCT() { return VolumeF({8, 8, 8}, Vec3(1, 1, 1), Vec3(0, 0, 0), Mat3::Identity(), -1000.0f); }

VolumeF smallTorso() {
  PhantomGrid g;
  g.size = {73, 56, 80};
  g.spacing = Vec3(4, 4, 5);
  g.supersampling = 2;
  return generateTorsoPhantom(g);
}

} // namespace

TEST(Simulation, PoissonCountsHaveTheRightMeanAndVariance) {
  const CArmCamera cam(1000, 1000, 1000, Vec2(0.3, 0.3));
  const Mat4 pose = makeTranslation(Vec3(0, 0, 600));
  SimulationOptions o;
  o.muAir = 0;
  o.includeFrame = false;
  o.focalSpot = 0;
  o.photons = 2000;
  const SimulatedFluoro s = simulateFluoro(airCT(), FrameDefinition{}, cam, pose, Mat4::Identity(), o);
  cv::Scalar mean, sd;
  cv::meanStdDev(s.counts, mean, sd);
  EXPECT_NEAR(mean[0], 2000.0, 20.0);          // +-1%
  EXPECT_NEAR(sd[0] * sd[0], 2000.0, 60.0);    // +-3%
  EXPECT_EQ(cv::countNonZero(s.noiseFree), 0); // L == 0 exactly
}

TEST(Simulation, NoisyLineIntegralHasTheDeltaMethodBias) {
  // Docs/Algorithms.md 7.f: with L == 1 and N0 = 2000 the mean of -ln(k / N0) is about
  // 1 + 1 / (2 lambda), lambda = N0 e^-1 = 735.8. The estimator's bias depends on lambda
  // only, so the same holds for L == 0 with N0 = lambda: mean of -ln(k / lambda) = 1 / (2 lambda).
  const CArmCamera cam(1000, 1000, 1000, Vec2(0.3, 0.3));
  SimulationOptions o;
  o.muAir = 0;
  o.includeFrame = false;
  o.focalSpot = 0;
  o.photons = 2000 * std::exp(-1.0);
  const SimulatedFluoro s =
      simulateFluoro(airCT(), FrameDefinition{}, cam, makeTranslation(Vec3(0, 0, 600)), Mat4::Identity(), o);
  const double lambda = o.photons;
  EXPECT_NEAR(cv::mean(s.lineIntegral)[0], 1.0 / (2 * lambda), 2e-4);
}

TEST(Simulation, ResultDoesNotDependOnThreadCount) {
  const VolumeF ct = smallTorso();
  const CArmCamera cam(120, 100, 1000, Vec2(2.4, 2.4));
  const CasePoses p = makeCasePoses(CaseScenario{}, ct.center());
  SimulationOptions o;
  o.threads = 1;
  const SimulatedFluoro a = simulateFluoro(ct, bundledFrame(), cam, p.patientToSource, p.FGToSource, o);
  o.threads = 3;
  const SimulatedFluoro b = simulateFluoro(ct, bundledFrame(), cam, p.patientToSource, p.FGToSource, o);
  EXPECT_EQ(cv::norm(a.counts, b.counts, cv::NORM_INF), 0.0);
}

TEST(Simulation, HUToMuKeepsAir) {
  EXPECT_FLOAT_EQ(huToMuWithAir(-1000, 0.02, 0.0001), 0.0001f);
  EXPECT_FLOAT_EQ(huToMuWithAir(0, 0.02, 0.0001), 0.02f);
  EXPECT_FLOAT_EQ(huToMuWithAir(-3000, 0.02, 0.0001), 0.0f);
  EXPECT_NEAR(focalSpotBlurSigmaPx(0.6, 1000, 600, 0.29), 0.6 * (1000.0 / 600 - 1) / 2.3548 / 0.29, 1e-12);
}

TEST(Simulation, SphereChordClosedForm) {
  const Vec3 c(0, 0, 500);
  for (double d : {0.0, 1.0, 1.9, 2.5}) {
    const double chord = sphereChord(Vec3::Zero(), Vec3(d, 0, 1000), c, 2.0);
    // The ray passes at perpendicular distance ~ d/2 from the centre (it tilts by d/1000).
    const double rho = 500 * d / std::hypot(d, 1000.0);
    EXPECT_NEAR(chord, rho < 2 ? 2 * std::sqrt(4 - rho * rho) : 0.0, 1e-9);
  }
}

TEST(Simulation, CasePosesAreConsistent) {
  const Vec3 centre(3, -20, 100);
  CaseScenario s;
  s.primaryDeg = 20;
  s.secondaryDeg = -10;
  s.initErrorMm = 7;
  s.initErrorDeg = 4;
  const CasePoses p = makeCasePoses(s, centre);
  EXPECT_LT((p.FGToSource * p.patientToFG - p.patientToSource).norm(), 1e-9);
  // The isocentre (CT centre) lies on the principal ray at SOD.
  const Vec3 iso = transformPoint(p.patientToSource, centre);
  EXPECT_NEAR(iso.x(), 0, 1e-9);
  EXPECT_NEAR(iso.y(), 0, 1e-9);
  EXPECT_NEAR(iso.z(), 600, 1e-9);
  // The init error is exactly as requested, at the CT centre and in rotation.
  const Vec3 a = transformPoint(p.patientToFG, centre), b = transformPoint(p.initPatientToFG, centre);
  EXPECT_NEAR((a - b).norm(), 7.0, 1e-9);
  const Mat3 dR = p.patientToFG.topLeftCorner<3, 3>().transpose() * p.initPatientToFG.topLeftCorner<3, 3>();
  EXPECT_NEAR(rotationAngle(dR) * 180 / M_PI, 4.0, 1e-9);
  // A patient movement changes where the patient is, not where the frame is.
  CaseScenario moved = s;
  moved.patientShift = Vec3(10, 0, -5);
  const CasePoses q = makeCasePoses(moved, centre);
  EXPECT_LT((q.FGToSource - p.FGToSource).norm(), 1e-12);
  EXPECT_NEAR((transformPoint(q.patientToFG, centre) - transformPoint(p.patientToFG, centre)).norm(),
              std::hypot(10.0, 5.0), 1e-9);
  s.sod = -1;
  EXPECT_THROW(makeCasePoses(s, centre), InputError);
}

TEST(Simulation, FiducialBlobsCentreOnTrueProjections) {
  const FrameDefinition frame = bundledFrame();
  const VolumeF ct = smallTorso();
  const CArmCamera cam(1017, 1017, 1000, Vec2(0.29, 0.29));
  for (double primary : {0.0, 15.0}) {
    CaseScenario sc;
    sc.primaryDeg = primary;
    sc.secondaryDeg = primary > 0 ? -10 : 0;
    const CasePoses p = makeCasePoses(sc, ct.center());
    SimulationOptions o;
    o.noise = false;
    const SimulatedFluoro with = simulateFluoro(ct, frame, cam, p.patientToSource, p.FGToSource, o);
    o.frame.fiducials = false;
    const SimulatedFluoro without = simulateFluoro(ct, frame, cam, p.patientToSource, p.FGToSource, o);
    const cv::Mat blob = with.lineIntegral - without.lineIntegral;
    // Projected blob radius (px) of a sphere: r * magnification / pixel spacing.
    auto radiusPx = [&](const Fiducial& f) {
      return f.diameter / 2 * cam.sid() / transformPoint(p.FGToSource, f.center).z() / cam.pixelSpacing().x();
    };
    int measured = 0;
    for (const Fiducial& f : frame.fiducials) {
      const Vec2 uv = cam.project(p.FGToSource, f.center);
      const int r = int(std::ceil(radiusPx(f))) + 3;
      // Blobs of the two layers overlap in oblique views (the detector must reject such
      // pairs); measure the isolated ones.
      bool isolated = true;
      for (const Fiducial& g : frame.fiducials)
        if (g.id != f.id && (cam.project(p.FGToSource, g.center) - uv).norm() < r + radiusPx(g) + 1) isolated = false;
      if (!isolated || uv.x() < r || uv.y() < r || uv.x() > cam.width() - 1 - r || uv.y() > cam.height() - 1 - r)
        continue;
      double w = 0, su = 0, sv = 0;
      for (int v = int(uv.y()) - r; v <= int(uv.y()) + r; ++v)
        for (int u = int(uv.x()) - r; u <= int(uv.x()) + r; ++u) {
          const double x = std::max(0.0f, blob.at<float>(v, u));
          w += x;
          su += x * u;
          sv += x * v;
        }
      ASSERT_GT(w, 0) << "fiducial " << f.id << " left no blob";
      const Vec2 c(su / w, sv / w);
      EXPECT_LT((c - uv).norm(), 0.3) << "fiducial " << f.id << " primary " << primary;
      ++measured;
    }
    EXPECT_GE(measured, 12);
  }
}

TEST(Simulation, BoneTargetsAreInBoneAndInView) {
  const VolumeF ct = smallTorso();
  const CArmCamera cam(200, 200, 1000, Vec2(1.5, 1.5));
  const CasePoses p = makeCasePoses(CaseScenario{}, ct.center());
  const auto t = sampleBoneTargets(ct, cam, p.patientToSource, 12, 300, 3);
  ASSERT_EQ(t.size(), 12u);
  for (const Vec3& x : t) {
    const Vec3 c = ct.continuousIndex(x);
    EXPECT_GE(ct.at(int(std::lround(c.x())), int(std::lround(c.y())), int(std::lround(c.z()))), 300.0f);
    const Vec2 uv = cam.project(p.patientToSource, x);
    EXPECT_GT(uv.x(), 0);
    EXPECT_LT(uv.x(), 199);
  }
  EXPECT_EQ(sampleBoneTargets(ct, cam, p.patientToSource, 12, 300, 3), t); // deterministic
  EXPECT_TRUE(sampleBoneTargets(airCT(), cam, p.patientToSource, 5).empty());
}

TEST(Simulation, RejectsBadInput) {
  const CArmCamera cam(64, 64, 1000, Vec2(1, 1));
  Mat4 bad = makeTranslation(Vec3(0, 0, 600));
  bad(0, 0) = 1.5;
  EXPECT_THROW(simulateFluoro(airCT(), FrameDefinition{}, cam, bad, Mat4::Identity()), InputError);
  SimulationOptions o;
  o.photons = 0;
  EXPECT_THROW(simulateFluoro(airCT(), FrameDefinition{}, cam, makeTranslation(Vec3(0, 0, 600)), Mat4::Identity(), o),
               InputError);
  EXPECT_THROW(simulateFluoro(VolumeF{}, FrameDefinition{}, cam, makeTranslation(Vec3(0, 0, 600)), Mat4::Identity()),
               InputError);
  EXPECT_THROW(frameLineIntegral(bundledFrame(), cam, bad), InputError);
}
