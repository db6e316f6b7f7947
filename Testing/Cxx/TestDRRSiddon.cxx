// Exact path-length tracer (Siddon / Jacobs): closed-form oracles on boxes whose faces lie
// on voxel boundaries (Docs/Algorithms.md 7.a, 7.b), where the exact answer is attainable to
// rounding.
#include "Core/Error.h"
#include "DRR/SiddonTracer.h"
#include "TestDRRSupport.h"

#include <gtest/gtest.h>

#include <random>

using namespace mtfn;
using namespace mtfn::drrtest;

namespace {

// A box of voxels [a, b) (indices) with value mu inside a grid; returns also the box's
// physical extent (voxel boundaries).
struct BoxVolume {
  AttenuationVolume vol;
  Vec3 lo, hi;
};

BoxVolume makeBox(std::array<int, 3> n, const Vec3& spacing, const Vec3& origin, std::array<int, 3> a,
                  std::array<int, 3> b, float mu) {
  VolumeF v(n, spacing, origin);
  for (int k = a[2]; k < b[2]; ++k)
    for (int j = a[1]; j < b[1]; ++j)
      for (int i = a[0]; i < b[0]; ++i) v.at(i, j, k) = mu;
  BoxVolume out{AttenuationVolume::fromMu(v), {}, {}};
  for (int d = 0; d < 3; ++d) {
    out.lo[d] = origin[d] + (a[d] - 0.5) * spacing[d];
    out.hi[d] = origin[d] + (b[d] - 0.5) * spacing[d];
  }
  return out;
}

} // namespace

TEST(DRRSiddon, CubeAlongAxisThroughCentre) { // Docs/Algorithms.md 7.a
  // 100 mm cube of 1 mm voxels, mu = 0.02/mm: L = 2 exactly.
  const BoxVolume b = makeBox({100, 100, 100}, Vec3(1, 1, 1), Vec3(0.5, 0.5, 0.5), {0, 0, 0}, {100, 100, 100}, 0.02f);
  const double mu = static_cast<double>(0.02f);
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 p1(50, 50, 50), p2(50, 50, 50);
    p1[axis] = -300;
    p2[axis] = 400;
    EXPECT_NEAR(siddonLineIntegral(b.vol, p1, p2), mu * 100, 1e-12) << "axis " << axis;
    EXPECT_NEAR(siddonLineIntegral(b.vol, p2, p1), mu * 100, 1e-12) << "reversed, axis " << axis;
    // Off the centre line, inside a voxel row rather than on a boundary plane.
    p1 += Vec3(0.3, -11.7, 20.2).cwiseProduct(Vec3::Ones() - Vec3::Unit(axis));
    p2 += Vec3(0.3, -11.7, 20.2).cwiseProduct(Vec3::Ones() - Vec3::Unit(axis));
    EXPECT_NEAR(siddonLineIntegral(b.vol, p1, p2), mu * 100, 1e-12) << "off-centre, axis " << axis;
  }
}

TEST(DRRSiddon, CubeBodyDiagonal) { // Docs/Algorithms.md 7.b
  const BoxVolume b = makeBox({100, 100, 100}, Vec3(1, 1, 1), Vec3(0.5, 0.5, 0.5), {0, 0, 0}, {100, 100, 100}, 0.02f);
  const double mu = static_cast<double>(0.02f);
  const Vec3 dir = Vec3(1, 1, 1).normalized();
  int visits = 0;
  const double L = siddonLineIntegral(b.vol, Vec3(50, 50, 50) - 400 * dir, Vec3(50, 50, 50) + 500 * dir, &visits);
  EXPECT_NEAR(L, mu * 100 * std::sqrt(3.0), 1e-9 * L);
  EXPECT_LE(visits, 300);
  EXPECT_GE(visits, 100);
  // The other three body diagonals.
  for (const Vec3& d : {Vec3(-1, 1, 1), Vec3(1, -1, 1), Vec3(1, 1, -1)}) {
    const Vec3 u = d.normalized();
    const double l = siddonLineIntegral(b.vol, Vec3(50, 50, 50) - 400 * u, Vec3(50, 50, 50) + 400 * u);
    EXPECT_NEAR(l, mu * 100 * std::sqrt(3.0), 1e-9 * l) << d.transpose();
  }
}

TEST(DRRSiddon, RandomRaysThroughAnisotropicBoxesAreExact) {
  // Two nested boxes on voxel boundaries of an anisotropic, offset grid: for any segment
  // L = mu_outer * chord(outer) + (mu_inner - mu_outer) * chord(inner).
  const std::array<int, 3> n{40, 33, 27};
  const Vec3 sp(1.3, 0.7, 2.1), org(-20.0, 5.5, 100.25);
  VolumeF v(n, sp, org);
  const std::array<int, 3> oa{3, 2, 4}, ob{37, 30, 21}, ia{10, 9, 8}, ib{21, 25, 15};
  const float muO = 0.017f, muI = 0.041f;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const bool inO = i >= oa[0] && i < ob[0] && j >= oa[1] && j < ob[1] && k >= oa[2] && k < ob[2];
        const bool inI = i >= ia[0] && i < ib[0] && j >= ia[1] && j < ib[1] && k >= ia[2] && k < ib[2];
        v.at(i, j, k) = inI ? muI : inO ? muO : 0.0f;
      }
  const AttenuationVolume vol = AttenuationVolume::fromMu(v);
  auto boxOf = [&](std::array<int, 3> a, std::array<int, 3> b, Vec3& lo, Vec3& hi) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = org[d] + (a[d] - 0.5) * sp[d];
      hi[d] = org[d] + (b[d] - 0.5) * sp[d];
    }
  };
  Vec3 loO, hiO, loI, hiI;
  boxOf(oa, ob, loO, hiO);
  boxOf(ia, ib, loI, hiI);
  const Vec3 centre = 0.5 * (loO + hiO);

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1, 1);
  int hits = 0;
  for (int r = 0; r < 2000; ++r) {
    Vec3 d(uni(rng), uni(rng), uni(rng));
    if (d.norm() < 0.1) continue;
    d.normalize();
    const Vec3 off(15 * uni(rng), 15 * uni(rng), 15 * uni(rng));
    // Segments that start or end inside the volume too: the tracer must clip to [p1, p2].
    const Vec3 p1 = centre + off - (20 + 80 * (uni(rng) + 1)) * d;
    const Vec3 p2 = centre + off + (20 + 80 * (uni(rng) + 1)) * d;
    const double expected = static_cast<double>(muO) * chordBox(p1, p2, loO, hiO) +
                            (static_cast<double>(muI) - muO) * chordBox(p1, p2, loI, hiI);
    const double got = siddonLineIntegral(vol, p1, p2);
    ASSERT_NEAR(got, expected, 1e-9 * std::max(expected, 1e-3)) << "ray " << r;
    hits += expected > 0;
  }
  EXPECT_GT(hits, 1000);
}

TEST(DRRSiddon, RaysAlongBoundaryPlanesAndGrazingFaces) {
  const BoxVolume b = makeBox({20, 20, 20}, Vec3(1, 1, 1), Vec3(0, 0, 0), {5, 5, 5}, {15, 15, 15}, 0.03f);
  const double mu = static_cast<double>(0.03f);
  // Along x, exactly on the plane y = 9.5 between voxel rows 9 and 10 (both inside).
  EXPECT_NEAR(siddonLineIntegral(b.vol, Vec3(-50, 9.5, 9.1), Vec3(60, 9.5, 9.1)), mu * 10, 1e-12);
  // Axis-aligned rays with a coordinate exactly on the box's outer voxel boundary: the box
  // face y = 4.5 (the inside voxels start there) is attributed to the row above it.
  const double onFace = siddonLineIntegral(b.vol, Vec3(-50, 4.5, 9.1), Vec3(60, 4.5, 9.1));
  EXPECT_TRUE(onFace == 0.0 || std::abs(onFace - mu * 10) < 1e-12) << onFace;
  // Diagonal ray in the plane z = 9.1 through the box's corners (4.5, 4.5) and (14.5, 14.5).
  const double l = siddonLineIntegral(b.vol, Vec3(-5.5, -5.5, 9.1), Vec3(24.5, 24.5, 9.1));
  EXPECT_NEAR(l, mu * 10 * std::sqrt(2.0), 1e-12);
  // Misses: parallel beside the grid, and a segment that stops before it.
  EXPECT_EQ(siddonLineIntegral(b.vol, Vec3(-50, 25, 9), Vec3(60, 25, 9)), 0.0);
  EXPECT_EQ(siddonLineIntegral(b.vol, Vec3(-50, 9, 9), Vec3(-10, 9, 9)), 0.0);
  // A segment ending inside the box integrates only up to its end.
  EXPECT_NEAR(siddonLineIntegral(b.vol, Vec3(-50, 9, 9), Vec3(7.25, 9, 9)), mu * (7.25 - 4.5), 1e-12);
}

TEST(DRRSiddon, ImageMatchesPerRayTracer) {
  const BoxVolume b = makeBox({30, 24, 20}, Vec3(2, 1.5, 1), Vec3(-30, -18, -10), {4, 3, 2}, {26, 20, 17}, 0.02f);
  const CArmCamera cam(41, 29, 1000.0, Vec2(2.0, 2.5), Vec2(18.3, 15.9));
  const Mat4 pose = lookAt(Vec3(480, -250, 120), Vec3(2, -3, 1), Vec3(0, 0, 1));
  const cv::Mat img = siddonDrr(b.vol, cam, pose, 2);
  ASSERT_EQ(img.type(), CV_32F);
  ASSERT_EQ(img.cols, 41);
  ASSERT_EQ(img.rows, 29);
  const Mat4 toPatient = invertRigid(pose);
  const Vec3 src = transformPoint(toPatient, Vec3::Zero());
  int nonzero = 0;
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const Vec3 det = transformPoint(toPatient, cam.detectorPoint(u, v));
      const double expected = static_cast<double>(0.02f) * chordBox(src, det, b.lo, b.hi);
      ASSERT_NEAR(img.at<float>(v, u), expected, 1e-6 * std::max(1.0, expected)) << u << "," << v;
      nonzero += expected > 0;
    }
  EXPECT_GT(nonzero, 100);
  EXPECT_LT(nonzero, cam.width() * cam.height()); // the box's silhouette is inside the image
}

TEST(DRRSiddon, BadInputThrows) {
  const BoxVolume b = makeBox({10, 10, 10}, Vec3(1, 1, 1), Vec3(0, 0, 0), {2, 2, 2}, {8, 8, 8}, 0.02f);
  const CArmCamera cam(16, 16, 1000.0, Vec2(1, 1));
  const Mat4 pose = lookAt(Vec3(5, 5, -600), Vec3(5, 5, 5), Vec3(0, 1, 0));
  EXPECT_THROW(siddonLineIntegral(AttenuationVolume(), Vec3(0, 0, 0), Vec3(1, 1, 1)), InputError);
  EXPECT_THROW(siddonLineIntegral(b.vol, Vec3(0, NAN, 0), Vec3(1, 1, 1)), InputError);
  EXPECT_THROW(siddonDrr(AttenuationVolume(), cam, pose), InputError);
  EXPECT_THROW(siddonDrr(b.vol, CArmCamera(), pose), InputError);
  Mat4 scaled = pose;
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_THROW(siddonDrr(b.vol, cam, scaled), InputError);
  EXPECT_THROW(siddonDrr(b.vol, cam, lookAt(Vec3(5, 5, 5), Vec3(5, 5, 50), Vec3(0, 1, 0))), InputError);
  EXPECT_THROW(siddonDrr(b.vol, cam, pose, 1, cv::Mat(8, 8, CV_8U, cv::Scalar(1))), InputError);
}
