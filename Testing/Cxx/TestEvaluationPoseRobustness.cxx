// Fast subsets of the pose-robustness study (Evaluation/PoseRobustness.h): each coil-pattern
// family at the strongest traces, each sphere material, distractor beads, needles, ECG
// electrodes and stent wires, a mirrored view, on a random valid layout
// seen through the frame alone. Oracle: the simulator's true T_FG^Source and projections;
// never a wrong label, and the pose within 0.5 deg where it is given.
#include "Core/Error.h"
#include "Evaluation/PoseRobustness.h"
#include "IO/CaseIO.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

using namespace mtfn;

namespace {

FrameDefinition bundled() { return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json"); }
VolumeF air() { return VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f); }

PoseRobustnessCase nearAP() {
  PoseRobustnessCase c;
  c.primaryDeg = 8;
  c.secondaryDeg = -6;
  c.sid = 1100;
  c.sod = 640;
  c.fgDepth = 150;
  c.principalOffsetPx = Vec2(30, -20);
  c.seed = 3;
  return c;
}

void expectPose(const PoseRobustnessRow& r, const std::string& what) {
  std::cout << what << ": " << r.status << ", " << r.correct << " of " << r.inView << " in view, " << r.wrong
            << " wrong, " << r.rotationErrorDeg << " deg, " << r.translationErrorMm << " mm " << r.reason << "\n";
  EXPECT_EQ(r.wrong, 0) << what;
  EXPECT_TRUE(r.status == "ok" || r.status == "flagged") << what << ": " << r.reason;
  EXPECT_GE(r.correct, int(0.9 * r.inView)) << what;
  EXPECT_LT(r.rotationErrorDeg, 0.5) << what;
  EXPECT_LT(r.translationErrorMm, 1.0) << what;
}

} // namespace

TEST(PoseRobustness, DesignIsDeterministicAndWithinTheRanges) {
  PoseRobustnessOptions o;
  o.layouts = 3;
  o.viewsPerLayout = 10;
  const auto a = poseRobustnessDesign(o), b = poseRobustnessDesign(o);
  ASSERT_EQ(a.size(), 30u);
  int mirrored = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].key(), b[k].key());
    EXPECT_EQ(a[k].primaryDeg, b[k].primaryDeg);
    EXPECT_LE(std::abs(a[k].primaryDeg), 30);
    EXPECT_LE(std::abs(a[k].secondaryDeg), 30);
    EXPECT_GE(a[k].sid, 900);
    EXPECT_LE(a[k].sid, 1250);
    EXPECT_GE(a[k].sod / a[k].sid, 0.55);
    EXPECT_LE(a[k].sod / a[k].sid, 0.65);
    EXPECT_LE(a[k].principalOffsetPx.norm(), 50);
    EXPECT_GE(a[k].sphereDiameter, 2);
    EXPECT_LE(a[k].sphereDiameter, 6);
    mirrored += a[k].mirrored;
  }
  EXPECT_EQ(mirrored, 3);
  EXPECT_THROW(poseRobustnessDesign(PoseRobustnessOptions{0}), InputError);
}

// One random valid layout; each coil family (with scatter and MTF), each sphere material,
// distractor beads, and the view stored mirrored.
TEST(PoseRobustness, CoilFamiliesMaterialsDistractorsAndMirroredViews) {
  PoseRobustnessOptions o;
  const FrameDefinition layout = poseRobustnessLayout(o, 0, 4.0, bundled());
  ASSERT_EQ(layout.fiducials.size(), 19u);
  std::mt19937_64 rng(5);
  for (int family = 0; family < 3; ++family) {
    PoseRobustnessCase c = nearAP();
    c.variations = randomImagingVariations(rng);
    c.variations.sphereMaterial = ImagingVariations::SphereMaterial::Aluminium;
    c.variations.coils->family = static_cast<CoilPattern::Family>(family);
    // The strongest traces of the range (0.1 across 1.5 mm): before the trace removal a
    // grid hid all but a few spheres (Docs/Experiments-Pose.md "Pose robustness").
    c.variations.coils->lineIntegral = 0.1;
    c.variations.coils->traceWidthMm = 1.5;
    expectPose(runPoseRobustnessCase(c, layout, air(), o), "coil family " + std::to_string(family));
  }
  for (auto m : {ImagingVariations::SphereMaterial::Steel, ImagingVariations::SphereMaterial::TungstenCarbide}) {
    PoseRobustnessCase c = nearAP();
    c.variations.sphereMaterial = m;
    c.variations.automaticDose = true;
    expectPose(runPoseRobustnessCase(c, layout, air(), o), sphereMaterialName(m));
  }
  PoseRobustnessCase beads = nearAP();
  beads.distractorBeads = 6;
  expectPose(runPoseRobustnessCase(beads, layout, air(), o), "6 distractor beads");
  PoseRobustnessCase others = nearAP();
  std::mt19937_64 drng(9);
  for (auto k : {Distractor::Kind::Needle, Distractor::Kind::EcgElectrode, Distractor::Kind::StentWires})
    for (const Distractor& d : randomDistractors(drng, k, 2, CArmCamera(1017, 1017, 1100, Vec2(0.29, 0.29))))
      others.variations.distractors.push_back(d);
  expectPose(runPoseRobustnessCase(others, layout, air(), o), "needles, ECG electrodes, stent wires");
  PoseRobustnessCase mirrored = nearAP();
  mirrored.mirrored = true;
  const PoseRobustnessRow r = runPoseRobustnessCase(mirrored, layout, air(), o);
  EXPECT_EQ(r.status, "mirrored") << r.reason;
  EXPECT_EQ(r.wrong, 0);
  // The row's CSV line has as many fields as the header.
  const std::string line = poseRobustnessCsvLine(r), header = poseRobustnessCsvHeader();
  EXPECT_EQ(std::count(line.begin(), line.begin() + line.find('"'), ','),
            std::count(header.begin(), header.end(), ','));
}
