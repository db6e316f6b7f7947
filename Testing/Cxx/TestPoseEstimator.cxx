// The C-arm pose pipeline on simulated fluoroscopy (exact Siddon anatomy, analytic frame,
// blur and Poisson noise): the PnP pose matches the truth.
#include "Core/Error.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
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

const Fiducial& fiducialWithId(const FrameDefinition& frame, int id) {
  return *std::find_if(frame.fiducials.begin(), frame.fiducials.end(), [&](const Fiducial& f) { return f.id == id; });
}

/// Angle (deg) of the rotation between an estimated and the true T_FG^Source.
double rotationErrorDeg(const Mat4& estimate, const Mat4& truth) {
  return rotationAngle((estimate * invertRigid(truth)).topLeftCorner<3, 3>()) * 180 / M_PI;
}

/// Every matched id is right: its detection lies within `tolPx` of that id's truth projection.
void expectLabelsRight(const CArmPoseEstimate& e, const FrameDefinition& frame, const CArmCamera& cam,
                       const Mat4& truthFGToSource, double tolPx) {
  for (size_t n = 0; n < e.fiducialIds.size(); ++n) {
    const Fiducial& fid = fiducialWithId(frame, e.fiducialIds[n]);
    EXPECT_LT((e.uv[n] - cam.project(truthFGToSource, fid.center)).norm(), tolPx) << "id " << fid.id;
  }
}

} // namespace

// The raw-image detector (no decomposition residual) on this coarse phantom at 2000
// photons: 15-19 fiducials matched at about 1 px PnP RMS (the robust sphere fit's noise and
// what remains of the anatomy's steps; Docs/Pose.md). The synthetic oracles of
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
    EXPECT_GE(e.fiducialIds.size(), 12u) << primary << "/" << secondary;
    EXPECT_LT(e.pnpRmsPx, 2.0);
    EXPECT_LT(rotationErrorDeg(e.FGToSource, v.poses.FGToSource), 1.5) << primary << "/" << secondary;
    // In-plane error at the frame's centre (px): what 2D navigation sees.
    const Vec3 centre(0, 0, 20);
    EXPECT_LT((cam.project(e.FGToSource, centre) - cam.project(v.poses.FGToSource, centre)).norm(), 1.5);
    expectLabelsRight(e, frame, cam, v.poses.FGToSource, 8.0); // within a quarter blob
  }
}

// With a prior (the previous frame's pose), detection searches only around the prior's
// predicted pattern; a prior whose pattern lies far from the frame's (here 60 mm off, so
// the search box misses the spheres) falls back to the whole image. Oracle: the truth
// pose and projections, as above, and the prior-free result's matched count.
TEST(PoseEstimator, PriorSearchesNearItsPredictionAndFallsBack) {
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition frame = test::bundledFrame();
  CaseScenario s;
  s.primaryDeg = 10;
  s.secondaryDeg = 1;
  const SimulatedView v = simulate(s, cam);
  const size_t free = estimateCArmPose(v.L, cam, frame).fiducialIds.size();
  for (const Vec3& shift : {Vec3(3, -2, 5), Vec3(60, 0, 0)}) {
    CArmPoseOptions o;
    o.priorFGToSource =
        v.poses.FGToSource * makeRigid(Eigen::AngleAxisd(2 * M_PI / 180, Vec3::UnitX()).toRotationMatrix(), shift);
    const CArmPoseEstimate e = estimateCArmPose(v.L, cam, frame, o);
    EXPECT_GE(e.fiducialIds.size() + 2, free) << shift.transpose();
    EXPECT_GE(e.fiducialIds.size(), 12u) << shift.transpose();
    EXPECT_LT(rotationErrorDeg(e.FGToSource, v.poses.FGToSource), 1.5) << shift.transpose();
    expectLabelsRight(e, frame, cam, v.poses.FGToSource, 8.0);
  }
}

// Detection's scales and fits, and matching's hypotheses and refinements, run on several
// threads: the result must be the same to the last bit with one thread or three, with and
// without a prior.
TEST(PoseEstimator, ResultDoesNotDependOnTheThreadCount) {
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition frame = test::bundledFrame();
  CaseScenario s;
  s.primaryDeg = 10;
  s.secondaryDeg = 1;
  const SimulatedView v = simulate(s, cam);
  for (bool withPrior : {false, true}) {
    std::vector<CArmPoseEstimate> e;
    for (int threads : {1, 3}) {
      CArmPoseOptions o;
      o.threads = threads;
      if (withPrior) o.priorFGToSource = v.poses.FGToSource * makeRigid(Mat3::Identity(), Vec3(3, -2, 5));
      e.push_back(estimateCArmPose(v.L, cam, frame, o));
    }
    ASSERT_EQ(e[0].detections.size(), e[1].detections.size()) << "prior " << withPrior;
    for (size_t n = 0; n < e[0].detections.size(); ++n) {
      EXPECT_EQ(e[0].detections[n].uv, e[1].detections[n].uv);
      EXPECT_EQ(e[0].detections[n].diameterPx, e[1].detections[n].diameterPx);
    }
    EXPECT_EQ(e[0].fiducialIds, e[1].fiducialIds) << "prior " << withPrior;
    EXPECT_EQ(e[0].FGToSource, e[1].FGToSource) << "prior " << withPrior;
  }
}

/// The torso at the paper's CT spacing (0.8 x 0.8 x 0.5 mm, full 292 x 224 mm cross-section)
/// but only 120 mm long: the vertebral bodies, end plates and discs behind the frame have
/// the sharp edges of the paper-size phantom, in a volume that builds in about a second.
const VolumeF& paperSpacingTorso() {
  static const VolumeF v = [] {
    PhantomGrid g;
    g.size = {365, 280, 240};
    g.spacing = Vec3(0.8, 0.8, 0.5);
    g.supersampling = 2;
    return generateTorsoPhantom(g);
  }();
  return v;
}

// Issue #4: on the RAW image (no decomposition residual) at 2000 photons, the frame's
// spheres in front of the paper-spacing torso give >= 12 correctly labelled fiducials and
// a pose close to the truth. Oracles: the truth projections of the fiducial centres and
// the true T_FG^Source. Views: AP at SID 1000 and LAO 10 at SID 1250 (all 19 spheres in
// the image; beyond +-15 deg the frame 170 mm below the isocentre leaves the field of
// view); measured values for the wider sweep are in Docs/Pose.md.
TEST(PoseEstimator, RawTorsoImageGivesTwelveCorrectLabels) {
  const FrameDefinition frame = test::bundledFrame();
  struct Case {
    double primary, sid;
  };
  for (const Case& k : {Case{0, 1000}, Case{10, 1250}}) {
    const CArmCamera cam(1017, 1017, k.sid, Vec2(0.29, 0.29));
    CaseScenario s;
    s.primaryDeg = k.primary;
    const CasePoses poses = makeCasePoses(s, paperSpacingTorso().center());
    const cv::Mat L =
        simulateFluoro(paperSpacingTorso(), frame, cam, poses.patientToSource, poses.FGToSource).lineIntegral;
    const CArmPoseEstimate e = estimateCArmPose(L, cam, frame);
    const std::string view = "primary " + std::to_string(k.primary) + ", SID " + std::to_string(k.sid);
    EXPECT_GE(e.fiducialIds.size(), 12u) << view;
    const double f = cam.focalLengthPx().x();
    int correct = 0;
    for (size_t n = 0; n < e.fiducialIds.size(); ++n) {
      const Fiducial& fid = fiducialWithId(frame, e.fiducialIds[n]);
      const Vec3 x = transformPoint(poses.FGToSource, fid.center);
      // Right label: the detection lies within a quarter of its blob's diameter of the
      // truth projection of that id (neighbouring spheres are >= 0.9 diameters apart).
      if ((e.uv[n] - cam.project(x)).norm() < 0.25 * fid.diameter * f / x.z()) ++correct;
    }
    EXPECT_EQ(correct, static_cast<int>(e.fiducialIds.size())) << view;
    EXPECT_LT(rotationErrorDeg(e.FGToSource, poses.FGToSource), 0.5) << view;
    // Sub-pixel where navigation needs it: the pose reprojects every fiducial, matched or
    // not, within a pixel RMS of its truth projection (measured 0.3-0.7 px).
    double sq = 0;
    for (const Fiducial& fid : frame.fiducials)
      sq += (cam.project(e.FGToSource, fid.center) - cam.project(poses.FGToSource, fid.center)).squaredNorm();
    EXPECT_LT(std::sqrt(sq / frame.fiducials.size()), 1.0) << view;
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
      EXPECT_LT(rotationErrorDeg(e.FGToSource, T), 0.5);
      if (shift == 0.0) { EXPECT_EQ(e.fiducialIds.size(), 19u); }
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

// Progress and cancellation: the reports come in order (stage "pose", fractions 0, 0.6, 0.9,
// 1) and leave the estimate bit-identical to one without; a token cancelled before the call
// or from the first report (before detection) returns an estimate marked cancelled with
// nothing in it, and no more reports.
TEST(PoseEstimator, ProgressInOrderAndCancellation) {
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition frame = test::bundledFrame();
  CaseScenario s;
  s.primaryDeg = 10;
  const SimulatedView v = simulate(s, cam);
  const CArmPoseEstimate plain = estimateCArmPose(v.L, cam, frame);
  std::vector<ProgressUpdate> seen;
  RunControl control;
  control.progress = [&](const ProgressUpdate& u) { seen.push_back(u); };
  const CArmPoseEstimate reported = estimateCArmPose(v.L, cam, frame, {}, cv::Mat(), control);
  EXPECT_FALSE(reported.cancelled);
  EXPECT_EQ(reported.FGToSource, plain.FGToSource);
  EXPECT_EQ(reported.fiducialIds, plain.fiducialIds);
  ASSERT_EQ(seen.size(), 4u);
  const double expected[] = {0, 0.6, 0.9, 1};
  for (size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].stage, "pose");
    EXPECT_DOUBLE_EQ(seen[k].fraction, expected[k]);
  }
  EXPECT_EQ(seen.back().bestCost, plain.pnpRmsPx);

  RunControl cancelled;
  cancelled.cancel.cancel();
  const CArmPoseEstimate c = estimateCArmPose(v.L, cam, frame, {}, cv::Mat(), cancelled);
  EXPECT_TRUE(c.cancelled);
  EXPECT_TRUE(c.detections.empty());
  EXPECT_TRUE(c.fiducialIds.empty());

  RunControl fromReport;
  int reports = 0;
  fromReport.progress = [&](const ProgressUpdate&) {
    ++reports;
    fromReport.cancel.cancel();
  };
  EXPECT_TRUE(estimateCArmPose(v.L, cam, frame, {}, cv::Mat(), fromReport).cancelled);
  EXPECT_EQ(reports, 1);
}
