// 3D navigation: Eq. 2 against independent compositions, the reslice planes and sampler.
#include "Core/Error.h"
#include "Geometry/CArmCamera.h"
#include "Navigation/ReslicePlanes.h"
#include "Navigation/ToolPose.h"
#include "Navigation/ToolProjection.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

using namespace mtfn;

TEST(Navigation3D, TipThroughEq2ProjectsWhereEq1DrawsIt) {
  // Two independent chains: Eq. 1 projects the tip through P = K [I|0] T_FG^Source from FG;
  // Eq. 2 puts it in the CT, and the registered camera K [I|0] T_Patient^Source projects it
  // from there. With a consistent registration both land on the same pixel.
  std::mt19937_64 rng(7);
  const CArmCamera cam = test::paperCamera();
  for (int trial = 0; trial < 20; ++trial) {
    const Mat4 fgToSource = test::randomView(rng);
    const Mat4 patientToFG = test::perturbation(rng, 25, 80);
    const Mat4 patientToSource = fgToSource * patientToFG;
    const Mat4 trackerToFG = test::perturbation(rng, 30, 150);
    const Mat4 toolToTracker = test::perturbation(rng, 60, 120);
    const Vec3 tip(1, -2, 3), shaft(1, -2, 63);
    const Mat4 T = toolToPatient(patientToSource, fgToSource, trackerToFG, toolToTracker);
    EXPECT_TRUE(isRigid(T, 1e-9));
    const ToolInPatient t = toolInPatient(T, tip, shaft);
    const ProjectedTool eq1 = projectTool(cam.projectionMatrix(fgToSource), trackerToFG, toolToTracker, tip, shaft);
    EXPECT_LT((cam.project(patientToSource, t.tip) - eq1.tip).norm(), 1e-7);
    EXPECT_LT((cam.project(patientToSource, transformPoint(T, shaft)) - eq1.shaft).norm(), 1e-7);
    // Closed form: with the registration's patient pose, the tip in the CT is T_FG^Patient
    // applied to the tip in FG.
    const Vec3 tipFG = transformPoint(trackerToFG * toolToTracker, tip);
    EXPECT_LT((t.tip - transformPoint(invertRigid(patientToFG), tipFG)).norm(), 1e-9);
  }
}

TEST(Navigation3D, RoundTripAndTargetDistance) {
  std::mt19937_64 rng(8);
  const Mat4 pts = test::perturbation(rng, 20, 600), fts = test::perturbation(rng, 15, 500);
  const Mat4 tfg = test::perturbation(rng, 10, 80);
  // Given a wanted ToolToPatient, solve Eq. 2 for ToolToTracker and recompute it.
  const Mat4 wanted = test::perturbation(rng, 50, 40);
  const Mat4 toolToTracker = invertRigid(tfg) * invertRigid(fts) * pts * wanted;
  EXPECT_LT((toolToPatient(pts, fts, tfg, toolToTracker) - wanted).cwiseAbs().maxCoeff(), 1e-9);
  const ToolInPatient t =
      toolInPatient(wanted, Vec3::Zero(), Vec3(0, 0, 50), Vec3(3, 4, 12) + transformPoint(wanted, Vec3::Zero()));
  ASSERT_TRUE(t.targetDistanceMm);
  EXPECT_NEAR(*t.targetDistanceMm, 13.0, 1e-9);
  EXPECT_LT((t.direction + wanted.block<3, 1>(0, 2)).norm(), 1e-12); // shaft at +z: the needle points along -z
  EXPECT_THROW(toolInPatient(wanted, Vec3::Zero(), Vec3::Zero()), InputError);
}

TEST(Navigation3D, PlanesPassThroughTheTipAndContainTheNeedle) {
  const Vec3 tip(10, -20, 30), d = Vec3(1, 2, -2).normalized();
  const auto planes = reslicePlanesThroughTip(tip, d);
  EXPECT_EQ(planes[0].name, "axial");
  EXPECT_LT((planes[0].normal().cross(Vec3::UnitZ())).norm(), 1e-12);
  EXPECT_LT((planes[1].normal().cross(Vec3::UnitX())).norm(), 1e-12);
  EXPECT_LT((planes[2].normal().cross(Vec3::UnitY())).norm(), 1e-12);
  for (const auto& p : planes) {
    EXPECT_LT((p.origin - tip).norm(), 1e-12);
    EXPECT_NEAR(p.uAxis.norm(), 1, 1e-12);
    EXPECT_NEAR(p.vAxis.norm(), 1, 1e-12);
    EXPECT_NEAR(p.uAxis.dot(p.vAxis), 0, 1e-12);
    EXPECT_GT(p.normal().dot(p.uAxis.cross(p.vAxis)), 0.999);
  }
  // The needle plane contains the needle: a point 40 mm up its shaft is on it, straight above the tip.
  const PlanePoint q = toPlanePixel(planes[3], tip - 40 * d, 101, 101, 0.5);
  EXPECT_NEAR(q.distanceMm, 0, 1e-9);
  EXPECT_NEAR(q.px.x(), 50, 1e-9);
  EXPECT_NEAR(q.px.y(), 50 - 80, 1e-9);
  // Along z the needle plane is still defined.
  EXPECT_NEAR(reslicePlanesThroughTip(tip, Vec3::UnitZ())[3].uAxis.norm(), 1, 1e-12);
}

TEST(Navigation3D, ResliceOfALinearCTIsExact) {
  // HU = a.x + b: trilinear interpolation reproduces it exactly inside the CT, so every pixel
  // of any oblique plane has a closed-form value; outside it is `outside`.
  Mat3 dir = rotationFromEulerXYZ(Vec3(0.1, -0.2, 0.3));
  VolumeF ct({20, 18, 16}, Vec3(1.5, 2, 2.5), Vec3(-10, 5, 3), dir);
  const Vec3 a(2, -3, 5);
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 18; ++j)
      for (int i = 0; i < 20; ++i) ct.at(i, j, k) = float(a.dot(ct.physicalPoint(Vec3(i, j, k))) + 7);
  const Vec3 tip = ct.center();
  for (const auto& plane : reslicePlanesThroughTip(tip, Vec3(0.3, -0.5, 0.8).normalized())) {
    const int W = 61, H = 41;
    const double s = 0.7;
    const cv::Mat img = reslice(ct, plane, W, H, s, -5000.f);
    int inside = 0;
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        const Vec3 p = plane.origin + (c - (W - 1) / 2.0) * s * plane.uAxis + (r - (H - 1) / 2.0) * s * plane.vAxis;
        const Vec3 q = ct.continuousIndex(p);
        const bool in = (q.array() >= 0).all() && q.x() <= 19 && q.y() <= 17 && q.z() <= 15;
        if (!in) {
          EXPECT_EQ(img.at<float>(r, c), -5000.f);
          continue;
        }
        ++inside;
        EXPECT_NEAR(img.at<float>(r, c), a.dot(p) + 7, 2e-3) << plane.name << " " << c << "," << r;
      }
    EXPECT_GT(inside, W * H / 4) << plane.name;
    // The tip is drawn at the image centre.
    const cv::Mat drawn = drawReslice(img, plane, s, tip, tip - 10 * Vec3(0.3, -0.5, 0.8).normalized());
    EXPECT_EQ(drawn.type(), CV_8UC3);
  }
  EXPECT_THROW(reslice(ct, ReslicePlane{}, 0, 10, 1), InputError);
  EXPECT_THROW(reslice(ct, ReslicePlane{}, 10, 10, 0), InputError);
}
