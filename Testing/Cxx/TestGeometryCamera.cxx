// Camera oracles (Docs/Algorithms.md 0.a, 0.b; Docs/Conventions.md "Levels").
#include "Core/Error.h"
#include "Geometry/CArmCamera.h"
#include "Geometry/CArmPose.h"

#include <gtest/gtest.h>

#include <random>

using namespace mtfn;

namespace {
CArmCamera paperCamera() { return CArmCamera(1017, 1017, 1000.0, Vec2(0.29, 0.29)); }
} // namespace

TEST(Camera, PrincipalPointDefaultsToImageCentre) {
  const CArmCamera c(1017, 800, 1000.0, Vec2(0.29, 0.3));
  EXPECT_DOUBLE_EQ(c.principalPoint().x(), 508.0);
  EXPECT_DOUBLE_EQ(c.principalPoint().y(), 399.5);
}

TEST(Camera, PointOnPrincipalAxisLandsOnPrincipalPointAtAnyDepth) {
  const CArmCamera c(1017, 1017, 1000.0, Vec2(0.29, 0.29), Vec2(500.25, 512.75));
  for (double z : {1.0, 250.0, 600.0, 999.0, 5000.0}) {
    const Vec2 uv = c.project(Vec3(0, 0, z));
    EXPECT_NEAR(uv.x(), 500.25, 1e-12);
    EXPECT_NEAR(uv.y(), 512.75, 1e-12);
  }
}

TEST(Camera, LateralOffsetScalesWithMagnification) {
  const CArmCamera c(1017, 1017, 1000.0, Vec2(0.29, 0.31));
  for (double z : {400.0, 600.0, 800.0}) {
    for (double d : {-30.0, 5.0, 42.0}) {
      EXPECT_NEAR(c.project(Vec3(d, 0, z)).x(), 508.0 + (1000.0 / z) * d / 0.29, 1e-9);
      EXPECT_NEAR(c.project(Vec3(0, d, z)).y(), 508.0 + (1000.0 / z) * d / 0.31, 1e-9);
    }
  }
}

TEST(Camera, ProjectionMatrixMatchesProject) {
  const CArmCamera c = paperCamera();
  const Mat4 T = makeRigid(rotationFromEulerXYZ(Vec3(0.1, -0.2, 0.3)), Vec3(5, -7, 650));
  const Mat34 P = c.projectionMatrix(T);
  const Vec3 X(12.5, -3.0, 20.0);
  const Vec3 h = P * X.homogeneous();
  const Vec2 uv = c.project(T, X);
  EXPECT_NEAR(h.x() / h.z(), uv.x(), 1e-9);
  EXPECT_NEAR(h.y() / h.z(), uv.y(), 1e-9);
}

TEST(Camera, BackProjectionIsInverseOfProjection) {
  const CArmCamera c = paperCamera();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(0, 1016), Z(100, 1500);
  for (int n = 0; n < 100; ++n) {
    const double u = U(rng), v = U(rng), depth = Z(rng);
    const Ray r = c.rayThroughPixel(u, v);
    EXPECT_NEAR(r.direction.norm(), 1.0, 1e-12);
    const Vec3 p = r.origin + depth * r.direction;
    const Vec2 uv = c.project(p);
    EXPECT_NEAR(uv.x(), u, 1e-9);
    EXPECT_NEAR(uv.y(), v, 1e-9);
    EXPECT_NEAR(c.detectorPoint(u, v).z(), 1000.0, 1e-12);
  }
}

TEST(Camera, LevelsKeepRaysThroughPixelCentres) {
  // A level-k pixel is the average of a k x k block; its centre must be the same physical
  // ray as the centre of that block at full resolution, for any principal point.
  const CArmCamera full(1017, 1017, 1000.0, Vec2(0.29, 0.29), Vec2(503.3, 511.8));
  for (int k : {1, 2, 4, 8}) {
    const CArmCamera lev = full.atLevel(k);
    EXPECT_EQ(lev.width(), 1017 / k);
    EXPECT_DOUBLE_EQ(lev.pixelSpacing().x(), 0.29 * k);
    for (int j : {0, 7, lev.height() - 1}) {
      for (int i : {0, 3, lev.width() - 1}) {
        const double uFull = k * i + (k - 1) / 2.0, vFull = k * j + (k - 1) / 2.0;
        const Vec3 a = lev.rayThroughPixel(i, j).direction, b = full.rayThroughPixel(uFull, vFull).direction;
        EXPECT_LT((a - b).norm(), 1e-12) << "level " << k << " pixel " << i << "," << j;
      }
    }
  }
  EXPECT_NEAR(full.atLevel(8).principalPoint().x(), (503.3 + 0.5) / 8 - 0.5, 1e-12);
}

TEST(Camera, RejectsBadIntrinsics) {
  EXPECT_THROW(CArmCamera(0, 10, 1000, Vec2(0.3, 0.3)), InputError);
  EXPECT_THROW(CArmCamera(10, 10, -5, Vec2(0.3, 0.3)), InputError);
  EXPECT_THROW(CArmCamera(10, 10, 1000, Vec2(0.0, 0.3)), InputError);
  EXPECT_THROW(CArmCamera(10, 10, std::nan(""), Vec2(0.3, 0.3)), InputError);
  EXPECT_THROW(paperCamera().atLevel(0), InputError);
  EXPECT_THROW(CArmCamera(5, 5, 1000, Vec2(0.3, 0.3)).atLevel(8), InputError);
}

TEST(CArmPose, APViewAxesFollowDesign) {
  const Vec3 iso(10, 20, 30);
  const Mat4 S = sourceToLPSFromAngles(0, 0, 600, iso);
  EXPECT_TRUE(isRigid(S));
  const Mat3 R = S.topLeftCorner<3, 3>();
  EXPECT_LT((R.col(2) - Vec3(0, -1, 0)).norm(), 1e-12); // +z_Source anterior
  EXPECT_LT((R.col(1) - Vec3(0, 0, -1)).norm(), 1e-12); // +y_Source feet
  EXPECT_LT((R.col(0) - Vec3(-1, 0, 0)).norm(), 1e-12); // +x_Source patient's right
  // Source posterior of the isocentre (under the table), at SOD.
  EXPECT_LT((S.topRightCorner<3, 1>() - (iso + Vec3(0, 600, 0))).norm(), 1e-9);
  // The isocentre projects onto the principal point.
  const Vec3 isoSrc = transformPoint(invertRigid(S), iso);
  EXPECT_NEAR(isoSrc.x(), 0, 1e-9);
  EXPECT_NEAR(isoSrc.y(), 0, 1e-9);
  EXPECT_NEAR(isoSrc.z(), 600, 1e-9);
}

TEST(CArmPose, LAOMovesDetectorLeftAndCRAMovesItToTheHead) {
  const double deg = M_PI / 180;
  const Mat3 lao = sourceToLPSFromAngles(30 * deg, 0, 600, Vec3::Zero()).topLeftCorner<3, 3>();
  EXPECT_GT(lao.col(2).x(), 0.49); // detector direction has a +L (left) component
  EXPECT_NEAR(lao.col(2).z(), 0, 1e-12);
  const Mat3 cra = sourceToLPSFromAngles(0, 20 * deg, 600, Vec3::Zero()).topLeftCorner<3, 3>();
  EXPECT_NEAR(cra.col(2).z(), std::sin(20 * deg), 1e-12); // toward +S (head)
  // Combined: the angle between the principal ray and AP is acos(cos a cos b).
  const Mat3 both = sourceToLPSFromAngles(25 * deg, -15 * deg, 600, Vec3::Zero()).topLeftCorner<3, 3>();
  EXPECT_NEAR(both.col(2).dot(Vec3(0, -1, 0)), std::cos(25 * deg) * std::cos(15 * deg), 1e-12);
  EXPECT_LT(both.col(2).z(), 0); // CAU: detector toward the feet
}

// Round trip over the gantry's range (primary +-180, secondary +-89 deg): the angles of the
// rotation sourceToLPSFromAngles builds are the angles it was built from.
TEST(CArmPose, AnglesFromTheSourceRotationInvertTheAngles) {
  const double deg = M_PI / 180;
  for (double p : {-179.0, -120.0, -30.0, 0.0, 6.0, 17.8, 90.0, 178.0})
    for (double s : {-89.0, -40.0, 0.0, 15.0, 45.0, 89.0}) {
      const Mat3 R = sourceToLPSFromAngles(p * deg, s * deg, 600, Vec3(1, 2, 3)).topLeftCorner<3, 3>();
      const GantryAngles a = anglesFromSourceToLPS(R);
      EXPECT_NEAR(a.primary / deg, p, 1e-9) << p << "/" << s;
      EXPECT_NEAR(a.secondary / deg, s, 1e-9) << p << "/" << s;
    }
}

TEST(CArmPose, NominalFGFrameIsRightHandedAndPointsAsDesigned) {
  const Mat4 F = fgToLPSNominal(Vec3(1, 2, 3));
  EXPECT_TRUE(isRigid(F));
  EXPECT_LT((F.block<3, 1>(0, 2) - Vec3(0, -1, 0)).norm(), 1e-12); // +z_FG anterior
}
