// The registration on the artifact-free image (registerCaseDecomposed, `mtfn register
// --decompose`) against the raw image with the frame masked (today's default), on quick
// simulated cases: as accurate or better.
#include "Decomposition/DecomposedRegistration.h"
#include "Registration/Metrics.h"
#include "Simulation/TargetSampler.h"
#include "TestDecompositionSupport.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

TEST(DecompositionRegistration, ArtifactFreeImageRegistersAtLeastAsWell) {
  const VolumeF& ct = test::decompositionTorso();
  struct View {
    double primary, secondary;
  };
  double sumRaw = 0, sumDec = 0;
  int n = 0;
  for (const View vw : {View{0, 0}, View{10, 1}}) {
    CaseScenario s;
    s.primaryDeg = vw.primary;
    s.secondaryDeg = vw.secondary;
    const test::DecompositionView v = test::simulateDecompositionView(s);
    CArmSpec carm;
    carm.width = v.cam.width();
    carm.height = v.cam.height();
    carm.pixelSpacing = v.cam.pixelSpacing();
    carm.sid = v.cam.sid();
    carm.sod = s.sod;
    carm.angles = CArmSpec::Angles{s.primaryDeg, s.secondaryDeg};
    const CaseImage image{v.sim.lineIntegral, carm, test::bundledFrame(), v.poses.initPatientToFG};
    CaseRegistrationOptions ro;
    ro.intensity.seed = 1;
    const LevelVolumes volumes = prepareLevelVolumes(ct, carm, ro.intensity);
    const std::vector<Vec3> targets = sampleBoneTargets(ct, v.cam, v.poses.patientToSource, 20, 300, 1);
    ASSERT_FALSE(targets.empty());
    const CaseRegistrationReport raw = registerCase(image, &volumes, ct.center(), ro);
    FluoroDecomposition dec;
    const CaseRegistrationReport decd = registerCaseDecomposed(image, &volumes, ct.center(), ro, {}, &dec);
    ASSERT_TRUE(raw.result.PatientToSource && decd.result.PatientToSource);
    const double mpdRaw = meanProjectionDistance(targets, v.poses.patientToSource, *raw.result.PatientToSource, v.cam);
    const double mpdDec = meanProjectionDistance(targets, v.poses.patientToSource, *decd.result.PatientToSource, v.cam);
    std::cout << "view " << vw.primary << "/" << vw.secondary << ": mPD raw (frame masked) " << mpdRaw
              << " mm, artifact-free " << mpdDec << " mm; " << dec.fiducials.size() << " fiducials, "
              << dec.coilTraces.size() << " coil stretches removed; status " << statusName(decd.result.status) << "\n";
    // The pose's fields are reported as registerCase reports them.
    EXPECT_EQ(decd.result.fiducialsUsed, raw.result.fiducialsUsed);
    EXPECT_TRUE(decd.result.seconds.count("decompose"));
    EXPECT_NE(decd.result.status, RegistrationStatus::FallbackNaive);
    EXPECT_LT(mpdDec, kSuccessMpdMm);
    sumRaw += mpdRaw;
    sumDec += mpdDec;
    ++n;
  }
  // At least as accurate: the mean mPD no worse than the raw image's, within the
  // optimiser's scatter between two nearly equal images (0.05 mm).
  EXPECT_LE(sumDec / n, sumRaw / n + 0.05);
}
