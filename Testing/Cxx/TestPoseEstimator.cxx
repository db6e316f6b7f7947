// The C-arm pose pipeline on simulated fluoroscopy (exact Siddon anatomy, analytic frame,
// blur and Poisson noise): the PnP pose matches the truth.
#include "Core/Error.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

namespace {

const VolumeF& torso() {
  static const VolumeF v = [] {
    PhantomGrid g;
    g.size = {110, 84, 120};
    g.spacing = Vec3(2.67, 2.67, 3.33);
    g.supersampling = 2;
    return generateTorsoPhantom(g);
  }();
  return v;
}

struct SimulatedView {
  cv::Mat L;
  CasePoses poses;
};

SimulatedView simulate(const CaseScenario& s, const CArmCamera& cam) {
  SimulatedView v;
  v.poses = makeCasePoses(s, torso().center());
  v.L = simulateFluoro(torso(), test::bundledFrame(), cam, v.poses.patientToSource, v.poses.FGToSource).lineIntegral;
  return v;
}

} // namespace

// Measured with the raw-image detector (no decomposition residual) on this phantom at 2000
// photons: the sharp-edged digital vertebrae behind the frame bias some blob centroids by
// 1-3 px and overlapping blobs are dropped, so 7-19 fiducials are matched with 1-3 px RMS.
// The tolerances below are those of that regime (Docs/Pose.md); the synthetic oracles of
// TestPoseMatching and TestPoseDlt hold the algorithms to the exact bounds.
TEST(PoseEstimator, SimulatedViewsGiveTheTruePose) {
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition frame = test::bundledFrame();
  for (auto [primary, secondary] : {std::pair{0.0, 0.0}, {10.0, 1.0}, {-10.0, -1.0}, {15.0, -10.0}}) {
    CaseScenario s;
    s.primaryDeg = primary;
    s.secondaryDeg = secondary;
    const SimulatedView v = simulate(s, cam);
    const CArmPoseEstimate e = estimateCArmPose(v.L, cam, frame);
    std::cout << "view " << primary << "/" << secondary << ": " << e.fiducialIds.size() << " matched, rms " << e.pnpRmsPx << " rot err " << rotationAngle((e.FGToSource * invertRigid(v.poses.FGToSource)).topLeftCorner<3, 3>()) * 180 / M_PI << "\n";
    EXPECT_GE(e.fiducialIds.size(), 6u) << primary << "/" << secondary;
    EXPECT_LT(e.pnpRmsPx, 3.5);
    const Mat4 err = e.FGToSource * invertRigid(v.poses.FGToSource);
    EXPECT_LT(rotationAngle(err.topLeftCorner<3, 3>()) * 180 / M_PI, 1.5) << primary << "/" << secondary;
    // In-plane error at the frame's centre (px): what 2D navigation sees.
    const Vec3 centre(0, 0, 20);
    EXPECT_LT((cam.project(e.FGToSource, centre) - cam.project(v.poses.FGToSource, centre)).norm(), 1.5);
    // Every matched id is right: its detection lies within a quarter blob of the truth.
    for (size_t n = 0; n < e.fiducialIds.size(); ++n) {
      const auto& fid = *std::find_if(frame.fiducials.begin(), frame.fiducials.end(),
                                      [&](const Fiducial& f) { return f.id == e.fiducialIds[n]; });
      EXPECT_LT((e.uv[n] - cam.project(v.poses.FGToSource, fid.center)).norm(), 8.0) << "id " << fid.id;
    }
  }
}

/// The frame alone (air CT) without noise: blobs as exact as the simulator makes them.
cv::Mat cleanFrameImage(const CArmCamera& cam, const Mat4& FGToSource) {
  const VolumeF air({4, 4, 4}, Vec3(1, 1, 1), Vec3(0, 0, 0), Mat3::Identity(), -1000.0f);
  SimulationOptions o;
  o.noise = false;
  o.muAir = 0;
  return simulateFluoro(air, test::bundledFrame(), cam, makeTranslation(Vec3(0, 0, 600)), FGToSource, o).lineIntegral;
}

TEST(PoseEstimator, FewFiducialsInViewAreFlagged) {
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition frame = test::bundledFrame();
  for (double shift : {0.0, 75.0, 95.0}) {
    CaseScenario s;
    s.isocentreOffset = Vec3(shift, 0, 0); // the frame slides out of the field of view
    const Mat4 T = makeCasePoses(s, Vec3::Zero()).FGToSource;
    try {
      const CArmPoseEstimate e = estimateCArmPose(cleanFrameImage(cam, T), cam, frame);
      const bool flagged = std::find(e.flags.begin(), e.flags.end(), "low_fiducial_count") != e.flags.end();
      EXPECT_EQ(flagged, e.fiducialIds.size() < 12) << "shift " << shift;
      EXPECT_LT(rotationAngle((e.FGToSource * invertRigid(T)).topLeftCorner<3, 3>()) * 180 / M_PI, 0.5);
      if (shift == 0.0) EXPECT_EQ(e.fiducialIds.size(), 19u);
    } catch (const ProcessingError& e) {
      EXPECT_NE(std::string(e.what()).find("fiducials matched"), std::string::npos) << e.what();
      EXPECT_GT(shift, 0.0);
    }
  }
}

TEST(PoseEstimator, NoFrameNoPoseAndWrongSizeIsRefused) {
  const CArmCamera cam = test::paperCamera();
  SimulationOptions o;
  o.includeFrame = false;
  const CasePoses p = makeCasePoses(CaseScenario{}, torso().center());
  const cv::Mat L = simulateFluoro(torso(), test::bundledFrame(), cam, p.patientToSource, p.FGToSource, o).lineIntegral;
  EXPECT_THROW(estimateCArmPose(L, cam, test::bundledFrame()), ProcessingError);
  EXPECT_THROW(estimateCArmPose(cv::Mat(100, 100, CV_32F, cv::Scalar(0)), cam, test::bundledFrame()), InputError);
}

TEST(PoseEstimator, WrongSIDIsFlagged) {
  // Intrinsics self-check on clean blobs: the DLT's focal length recovers the true SID.
  const CArmCamera truthCam(1017, 1017, 1100.0, Vec2(0.29, 0.29));
  const CArmCamera readCam(1017, 1017, 1000.0, Vec2(0.29, 0.29)); // the SID read 10% short
  const Mat4 T = makeCasePoses(CaseScenario{}, Vec3::Zero()).FGToSource;
  const cv::Mat L = cleanFrameImage(truthCam, T);
  const CArmPoseEstimate e = estimateCArmPose(L, readCam, test::bundledFrame());
  EXPECT_NE(std::find(e.flags.begin(), e.flags.end(), "sid_mismatch"), e.flags.end()) << "DLT SID " << e.dltSid;
  EXPECT_NEAR(e.dltSid, 1100.0, 30.0);
  const CArmPoseEstimate ok = estimateCArmPose(L, truthCam, test::bundledFrame());
  EXPECT_EQ(std::find(ok.flags.begin(), ok.flags.end(), "sid_mismatch"), ok.flags.end()) << "DLT SID " << ok.dltSid;
}
