// 2D navigation: the tool chain u ~ P T_MT^FG T_Tool^MT x and the Table II metrics.
#include "Geometry/CArmCamera.h"
#include "Navigation/ToolProjection.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

using namespace mtfn;

TEST(Navigation, ToolAtAFiducialProjectsOntoItsBlob) {
  // Docs/Algorithms.md 6.b: the tip placed at a fiducial's FG position lands on its projection.
  std::mt19937_64 rng(31);
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition f = test::bundledFrame();
  const Mat4 fgToSource = test::randomView(rng);
  const Mat34 P = cam.projectionMatrix(fgToSource);
  const Mat4 trackerToFG = test::perturbation(rng, 30, 200);
  for (const Fiducial& fid : f.fiducials) {
    // A tool whose tip (10 mm along its z) sits on the fiducial.
    const Vec3 tipInTool(0, 0, 10);
    const Mat3 R = test::perturbation(rng, 40, 0).topLeftCorner<3, 3>();
    const Vec3 tipInTracker = transformPoint(invertRigid(trackerToFG), fid.center);
    const Mat4 toolToTracker = makeRigid(R, tipInTracker - R * tipInTool);
    const ProjectedTool t = projectTool(P, trackerToFG, toolToTracker, tipInTool, Vec3(0, 0, 60));
    EXPECT_TRUE(t.inFront);
    EXPECT_LT((t.tip - cam.project(fgToSource, fid.center)).norm(), 1e-8);
  }
}

TEST(Navigation, MetricsClosedForm) {
  ProjectedTool truth{{100, 100}, {100, 0}, true};
  ProjectedTool est{{103, 96}, {103 + 100 * std::sin(0.1), 96 - 100 * std::cos(0.1)}, true};
  const RoadmapError e = roadmapError(est, truth, Vec2(0.2, 0.3));
  EXPECT_NEAR(e.signedTipMm.x(), 0.6, 1e-12);
  EXPECT_NEAR(e.signedTipMm.y(), -1.2, 1e-12);
  EXPECT_NEAR(e.tipDistanceMm, std::hypot(0.6, 1.2), 1e-12);
  // Directions in detector mm: truth (0, 30) per 100 px, estimate rotated in px space.
  const Vec2 de(-100 * std::sin(0.1) * 0.2, 100 * std::cos(0.1) * 0.3), dt(0, 30);
  EXPECT_NEAR(e.angleDeg, std::acos(de.normalized().dot(dt.normalized())) * 180 / M_PI, 1e-9);
}

TEST(Navigation, OverlayDrawsTheNeedle) {
  cv::Mat L(200, 300, CV_32F, cv::Scalar(1.0));
  const cv::Mat o = drawRoadmap(L, ProjectedTool{{150, 100}, {50, 100}, true});
  EXPECT_EQ(o.type(), CV_8UC3);
  EXPECT_EQ(o.size(), L.size());
  const cv::Vec3b mid = o.at<cv::Vec3b>(100, 100), corner = o.at<cv::Vec3b>(10, 10);
  EXPECT_NE(mid, corner); // the needle is drawn where it is, not elsewhere
}
