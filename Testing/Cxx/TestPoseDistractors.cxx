// Distractors and FG coil patterns in the pose pipeline (issue 11 item 1): needles, ECG
// electrodes, stent wires and loose metal beads in the image (Simulation/Distractors.h), and
// each coil family at the strongest traces of the study's range, on the bundled frame near
// AP (the varied simulator, frame alone, 2000 photons). Oracle: the simulator's true
// T_FG^Source and sphere projections: never a wrong label, every blob near a distractor
// rejected (the report says why), the pose within 0.5 deg and 1 mm.
#include "Pose/CArmPoseEstimator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/ImagingVariations.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

namespace {

VolumeF air() { return VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f); }

struct Outcome {
  CArmPoseEstimate e;
  Mat4 truth;
  int wrong = 0, right = 0;
};

/// The view LAO 6 / CAU 4 with the variations; labels scored against the truth (right:
/// within a quarter diameter of that id's projection).
Outcome poseOf(const ImagingVariations& var, std::uint64_t seed) {
  const FrameDefinition frame = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  CaseScenario s;
  s.primaryDeg = 6;
  s.secondaryDeg = -4;
  const CasePoses poses = makeCasePoses(s, Vec3::Zero());
  SimulationOptions so;
  so.seed = seed;
  const cv::Mat L =
      simulateVariedFluoro(air(), frame, cam, poses.patientToSource, poses.FGToSource, so, var).lineIntegral;
  Outcome o;
  o.truth = poses.FGToSource;
  o.e = tryEstimateCArmPose(L, cam, frame);
  const double f = cam.focalLengthPx().x();
  for (size_t n = 0; n < o.e.fiducialIds.size(); ++n)
    for (const Fiducial& fid : frame.fiducials)
      if (fid.id == o.e.fiducialIds[n]) {
        const Vec3 x = transformPoint(o.truth, fid.center);
        ((o.e.uv[n] - cam.project(x)).norm() < 0.25 * fid.diameter * f / x.z() ? o.right : o.wrong)++;
      }
  return o;
}

double rotationErrorDeg(const Mat4& a, const Mat4& b) {
  return rotationAngle((a * invertRigid(b)).topLeftCorner<3, 3>()) * 180 / M_PI;
}

void expectGoodPose(const Outcome& o, const std::string& what, int minRight) {
  std::cout << what << ": " << o.e.report.summary() << (o.e.refusal.empty() ? "" : " | " + o.e.refusal) << "\n";
  ASSERT_TRUE(o.e.posed()) << what << ": " << o.e.refusal;
  EXPECT_EQ(o.wrong, 0) << what;
  EXPECT_GE(o.right, minRight) << what;
  EXPECT_LT(rotationErrorDeg(o.e.FGToSource, o.truth), 0.5) << what;
  const Vec3 c(0, 0, 20);
  EXPECT_LT((transformPoint(o.e.FGToSource, c) - transformPoint(o.truth, c)).norm(), 1.0) << what;
}

} // namespace

// Each distractor kind, three of it, over the image (some cross the frame's blobs).
TEST(PoseDistractors, NeedlesElectrodesStentsAndBeadsAreNeverMatched) {
  const CArmCamera cam = test::paperCamera();
  int kind = 0;
  for (auto k : {Distractor::Kind::Needle, Distractor::Kind::EcgElectrode, Distractor::Kind::StentWires,
                 Distractor::Kind::MetalBead}) {
    std::mt19937_64 rng(40 + kind++);
    ImagingVariations var;
    var.distractors = randomDistractors(rng, k, 3, cam);
    // One of them right beside the frame's pattern, where a blob could be taken for a sphere.
    var.distractors[0].uv = Vec2(430, 600);
    const Outcome o = poseOf(var, 11 + kind);
    expectGoodPose(o, distractorKindName(k), 16);
    // The report accounts for every blob: matched or rejected with a reason.
    EXPECT_EQ(o.e.report.matched + int(o.e.report.rejected.size()), o.e.report.detected);
  }
}

// The strongest traces of the study's range (0.1 across 1.5 mm), dense (pitch 8 mm), in
// each family: every sphere in view that the traces leave whole is posed, none wrong.
TEST(PoseDistractors, StrongCoilPatternsOfEachFamilyArePosed) {
  for (int family = 0; family < 3; ++family) {
    ImagingVariations var;
    CoilPattern p;
    p.family = static_cast<CoilPattern::Family>(family);
    p.traceWidthMm = 1.5;
    p.lineIntegral = 0.1;
    p.planeZ = -10;
    p.pitch = 8;
    p.innerHalfSize = 8;
    p.turns = 6;
    p.rotationDeg = 23;
    var.coils = p;
    var.mtfSigmaPx = 0.5;
    var.scatterFraction = 0.2;
    expectGoodPose(poseOf(var, 5 + family), "coil family " + std::to_string(family), 17);
  }
}
