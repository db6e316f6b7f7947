// Trilinear ray caster: closed forms (box, sphere, ellipsoid), agreement with the exact
// tracer, independence of threads and SIMD kernel, misses, rotation invariance
// (Docs/Algorithms.md 7.d), pyramid levels, bad input.
#include "Core/Error.h"
#include "DRR/RayCaster.h"
#include "DRR/SiddonTracer.h"
#include "TestDRRSupport.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <map>
#include <memory>
#include <random>

using namespace mtfn;
using namespace mtfn::drrtest;

namespace {

constexpr float kMu = 0.02f;

// For every pixel whose ray stays more than `margin` mm from the shape's surface (given as
// a callback: true when the ray is safely inside), |DRR - exact| <= tol * exact.
struct Checked {
  int pixels = 0;
  double worst = 0;
};

Checked compareWithExact(const cv::Mat& drr, const CArmCamera& cam, const Mat4& pose,
                         const std::function<double(const Vec3&, const Vec3&)>& exact,
                         const std::function<bool(const Vec3&, const Vec3&)>& safe) {
  Checked c;
  const Mat4 toPatient = invertRigid(pose);
  const Vec3 src = transformPoint(toPatient, Vec3::Zero());
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const Vec3 det = transformPoint(toPatient, cam.detectorPoint(u, v));
      if (!safe(src, det)) continue;
      const double e = exact(src, det);
      c.worst = std::max(c.worst, std::abs(drr.at<float>(v, u) - e) / e);
      ++c.pixels;
    }
  return c;
}

// Distance from point c to the line through p1, p2.
double lineDistance(const Vec3& p1, const Vec3& p2, const Vec3& c) {
  const Vec3 d = (p2 - p1).normalized();
  return (c - p1 - (c - p1).dot(d) * d).norm();
}

const AttenuationVolume& torso() {
  // 1.5 mm voxels, 0.9 of the grid holds the body; built once for the tests below.
  static const AttenuationVolume v = AttenuationVolume::fromMu(torsoLikeMu({120, 96, 100}, Vec3(1.5, 1.5, 1.5)));
  return v;
}

CArmCamera torsoCamera() { return CArmCamera(96, 80, 1000.0, Vec2(2.4, 2.6), Vec2(45.2, 41.7)); }

Mat4 torsoPose() { return lookAt(Vec3(150, -520, 90), Vec3(4, -2, 6), Vec3(0.1, 0, 1)); }

} // namespace

// The tests below hold for both sampling schemes of the ray caster.
class DRRRayCasterSampling : public ::testing::TestWithParam<RaySampling> {
protected:
  static RayCastOptions opt() {
    RayCastOptions o;
    o.sampling = GetParam();
    return o;
  }
};

INSTANTIATE_TEST_SUITE_P(Both, DRRRayCasterSampling, ::testing::Values(RaySampling::Uniform, RaySampling::VoxelPlanes),
                         [](const ::testing::TestParamInfo<RaySampling>& i) {
                           return std::string(i.param == RaySampling::Uniform ? "Uniform" : "VoxelPlanes");
                         });

TEST_P(DRRRayCasterSampling, BoxAlongAxesAndObliqueMatchesChord) {
  // 60 x 50 x 40 mm box of 1 mm voxels in a grid with a 10-voxel air margin.
  VolumeF v({80, 70, 60}, Vec3(1, 1, 1), Vec3(-39.5, -34.5, -29.5));
  const Vec3 lo(-30, -25, -20), hi(30, 25, 20);
  for (int k = 0; k < 60; ++k)
    for (int j = 0; j < 70; ++j)
      for (int i = 0; i < 80; ++i) {
        const Vec3 p = v.physicalPoint(Vec3(i, j, k));
        v.at(i, j, k) = (p.array() > lo.array()).all() && (p.array() < hi.array()).all() ? kMu : 0.0f;
      }
  const AttenuationVolume vol = AttenuationVolume::fromMu(v);
  const CArmCamera cam(64, 48, 1000.0, Vec2(0.8, 0.8));
  // "More than 2 voxels from any surface": the ray enters and leaves through faces at
  // points more than 2 voxels from every edge of the box.
  const double margin = 2.0;
  auto safe = [&](const Vec3& a, const Vec3& b) {
    const Vec3 D = b - a;
    double t0 = 0, t1 = 1;
    for (int ax = 0; ax < 3; ++ax) {
      if (D[ax] == 0) {
        if (a[ax] < lo[ax] + margin || a[ax] > hi[ax] - margin) return false;
        continue;
      }
      double ta = (lo[ax] - a[ax]) / D[ax], tb = (hi[ax] - a[ax]) / D[ax];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t1 <= t0) return false;
    for (const double t : {t0, t1}) {
      const Vec3 p = a + t * D;
      int nearFaces = 0; // coordinates within `margin` of a face plane (the crossed face is one)
      for (int ax = 0; ax < 3; ++ax) nearFaces += std::min(p[ax] - lo[ax], hi[ax] - p[ax]) < margin;
      if (nearFaces > 1) return false;
    }
    return true;
  };
  auto exact = [&](const Vec3& a, const Vec3& b) { return static_cast<double>(kMu) * chordBox(a, b, lo, hi); };
  for (const Vec3& from : {Vec3(0, 0, -700), Vec3(-650, 0, 0), Vec3(0, 600, 0), Vec3(-400, 330, -250)}) {
    const Mat4 pose = lookAt(from, Vec3(1.3, -0.7, 0.4), std::abs(from.z()) > 100 ? Vec3(0, 1, 0) : Vec3(0, 0, 1));
    const cv::Mat drr = castDrr(vol, cam, pose, opt());
    const Checked c = compareWithExact(drr, cam, pose, exact, safe);
    EXPECT_GT(c.pixels, 200) << from.transpose();
    EXPECT_LT(c.worst, 0.01) << from.transpose();
  }
}

TEST_P(DRRRayCasterSampling, SphereAndEllipsoidMatchChords) { // Docs/Algorithms.md 7.c
  // Sphere r = 50 mm, mu = 0.02/mm, 0.5 mm voxels with partial-volume edges; a ray's depth
  // is r minus its perpendicular distance from the centre.
  const Vec3 sc(1.0, -1.0, 1.5);
  const double r = 50.0, h = 0.5;
  const VolumeF vs = voxelise({214, 214, 214}, Vec3(h, h, h), Vec3(-53.25, -53.25, -53.25), Mat3::Identity(),
                              [&](const Vec3& p) { return (p - sc).norm() < r ? kMu : 0.0f; });
  const AttenuationVolume sphere = AttenuationVolume::fromMu(vs);
  const CArmCamera cam(70, 60, 1000.0, Vec2(2.6, 2.6), Vec2(33.0, 31.5));
  const Mat4 pose = lookAt(Vec3(300, 420, -250), sc, Vec3(0, 0, 1));
  const cv::Mat drr = castDrr(sphere, cam, pose, opt());
  auto exactSphere = [&](const Vec3& a, const Vec3& b) { return static_cast<double>(kMu) * chordSphere(a, b, sc, r); };
  // Rays more than 3 voxels inside the surface: within 1 %.
  const Checked c = compareWithExact(drr, cam, pose, exactSphere,
                                     [&](const Vec3& a, const Vec3& b) { return lineDistance(a, b, sc) < r - 3 * h; });
  EXPECT_GT(c.pixels, 1500);
  EXPECT_LT(c.worst, 0.01);
  // 2 to 3 voxels inside, the voxelised sphere itself departs from the analytic one by
  // more than 1 % (its partial-volume shell is blurred over a curved surface): there the
  // ray caster must be no worse than the exact tracer on the same voxels (5 % slack on
  // that error for the plane samples' different positions).
  auto shell = [&](const Vec3& a, const Vec3& b) {
    const double d = lineDistance(a, b, sc);
    return d >= r - 3 * h && d < r - 2 * h;
  };
  const Checked cs = compareWithExact(drr, cam, pose, exactSphere, shell);
  const Checked ss = compareWithExact(siddonDrr(sphere, cam, pose), cam, pose, exactSphere, shell);
  EXPECT_GT(cs.pixels, 20);
  EXPECT_LT(cs.worst, std::max(0.01, 1.05 * ss.worst));

  // Ellipsoid with rotated axes in an anisotropic grid. Rays more than 3 voxels inside:
  // the ray meets the homothetic ellipsoid shrunk by 3 of the largest voxel sides relative
  // to the smallest semi-axis.
  const Mat3 axes = rotationFromEulerXYZ(Vec3(0.3, -0.5, 0.8));
  const Vec3 radii(40, 25, 30), ec(-3, 4, 1);
  const Vec3 sp(0.6, 0.5, 0.75);
  auto inside = [&](const Vec3& p) { return (axes.transpose() * (p - ec)).cwiseQuotient(radii).squaredNorm() < 1.0; };
  const VolumeF ve = voxelise({120, 144, 96}, sp, Vec3(-38.7, -31.75, -34.6), Mat3::Identity(),
                              [&](const Vec3& p) { return inside(p) ? kMu : 0.0f; });
  const AttenuationVolume ell = AttenuationVolume::fromMu(ve);
  const double shrink = 1.0 - 3.0 * sp.maxCoeff() / radii.minCoeff();
  const Mat4 pose2 = lookAt(Vec3(-380, 100, 470), ec, Vec3(0, 1, 0));
  const cv::Mat drr2 = castDrr(ell, cam, pose2, opt());
  const Checked c2 = compareWithExact(
      drr2, cam, pose2,
      [&](const Vec3& a, const Vec3& b) { return static_cast<double>(kMu) * chordEllipsoid(a, b, ec, axes, radii); },
      [&](const Vec3& a, const Vec3& b) { return chordEllipsoid(a, b, ec, axes, shrink * radii) > 0.0; });
  EXPECT_GT(c2.pixels, 500);
  EXPECT_LT(c2.worst, 0.01);
}

TEST_P(DRRRayCasterSampling, AgreesWithSiddonOnTorsoLikeVolume) {
  const CArmCamera cam = torsoCamera();
  const Mat4 pose = torsoPose();
  const cv::Mat tri = castDrr(torso(), cam, pose, opt());
  const cv::Mat exact = siddonDrr(torso(), cam, pose);
  EXPECT_GT(maxValue(exact), 1.5);
  EXPECT_LT(relativeRms(tri, exact), 0.01);
  // The fields differ at the internal edges (Siddon's is a staircase, the trilinear one
  // ramps over a voxel), so pixels scatter around zero difference; no bias.
  EXPECT_LT(cv::mean(cv::abs(tri - exact))[0], 0.005 * cv::mean(exact)[0]);
  EXPECT_LT(std::abs(cv::mean(tri - exact)[0]), 0.001 * cv::mean(exact)[0]);
  if (GetParam() == RaySampling::Uniform) {
    // A finer step changes little (the default step already resolves the field).
    RayCastOptions fine = opt();
    fine.stepMm = 0.25;
    EXPECT_LT(relativeRms(castDrr(torso(), cam, pose, fine), tri), 0.002);
  }
}

TEST_P(DRRRayCasterSampling, ThreadCountDoesNotChangeTheImage) {
  const CArmCamera cam = torsoCamera();
  RayCastOptions o = opt();
  o.threads = 1;
  const cv::Mat a = castDrr(torso(), cam, torsoPose(), o);
  for (int t : {2, 3, 0}) {
    o.threads = t;
    const cv::Mat b = castDrr(torso(), cam, torsoPose(), o);
    // Every pixel depends on its own ray only: the images are identical bit for bit.
    EXPECT_EQ(maxAbsDiff(a, b), 0.0) << t << " threads";
  }
}

TEST_P(DRRRayCasterSampling, SimdKernelsAgreeWithScalar) {
  const CArmCamera cam = torsoCamera();
  RayCastOptions o = opt();
  o.kernel = SimdKernel::Scalar;
  const cv::Mat ref = castDrr(torso(), cam, torsoPose(), o);
  int tested = 0;
  for (SimdKernel k : {SimdKernel::AVX2, SimdKernel::AVX512, SimdKernel::Auto}) {
    if (!simdKernelSupported(k)) continue;
    o.kernel = k;
    const cv::Mat img = castDrr(torso(), cam, torsoPose(), o);
    EXPECT_LT(maxAbsDiff(img, ref), 1e-5 * maxValue(ref)) << simdKernelName(k);
    ++tested;
  }
  if (tested == 1) GTEST_SKIP() << "no SIMD kernel supported on this CPU; scalar only";
}

TEST_P(DRRRayCasterSampling, MaskCastsOnlyMaskedPixels) {
  const CArmCamera cam = torsoCamera();
  const cv::Mat full = castDrr(torso(), cam, torsoPose(), opt());
  cv::Mat mask(cam.height(), cam.width(), CV_8U, cv::Scalar(0));
  cv::circle(mask, cv::Point(40, 35), 22, cv::Scalar(255), -1);
  mask.at<unsigned char>(0, 95) = 1;
  RayCastOptions o = opt();
  o.mask = mask;
  const cv::Mat part = castDrr(torso(), cam, torsoPose(), o);
  int inMask = 0;
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      if (mask.at<unsigned char>(v, u)) {
        ++inMask;
        // Same rays, but a lane's neighbours differ, so allow float rounding.
        ASSERT_NEAR(part.at<float>(v, u), full.at<float>(v, u), 1e-5 * maxValue(full));
      } else {
        ASSERT_EQ(part.at<float>(v, u), 0.0f);
      }
    }
  EXPECT_GT(inMask, 1000);
}

TEST_P(DRRRayCasterSampling, RaysThatMissGiveExactlyZero) {
  const CArmCamera cam = torsoCamera();
  // The volume lies entirely beside the field of view.
  const cv::Mat away = castDrr(torso(), cam, lookAt(Vec3(0, -600, 0), Vec3(400, -600, 0), Vec3(0, 0, 1)), opt());
  EXPECT_EQ(cv::countNonZero(away), 0);
  // Behind the source: the segment to the detector never reaches it.
  const cv::Mat behind = castDrr(torso(), cam, lookAt(Vec3(0, -300, 0), Vec3(0, -900, 0), Vec3(0, 0, 1)), opt());
  EXPECT_EQ(cv::countNonZero(behind), 0);
  // Detector in front of the volume (SID shorter than the distance to the CT).
  const CArmCamera shortSid(96, 80, 100.0, Vec2(0.24, 0.26));
  EXPECT_EQ(cv::countNonZero(castDrr(torso(), shortSid, torsoPose(), opt())), 0);
  // Partly: the corner pixels of a zoomed-out view miss, and they are exactly 0.
  const CArmCamera wide(96, 80, 1000.0, Vec2(8, 8));
  const cv::Mat w = castDrr(torso(), wide, torsoPose(), opt());
  EXPECT_EQ(w.at<float>(0, 0), 0.0f);
  EXPECT_EQ(w.at<float>(79, 95), 0.0f);
  EXPECT_GT(w.at<float>(40, 48), 1.0f);
  // An all-air volume.
  const AttenuationVolume air = AttenuationVolume::fromMu(VolumeF({10, 10, 10}, Vec3(1, 1, 1), Vec3(0, 0, 0)));
  EXPECT_EQ(cv::countNonZero(castDrr(air, cam, lookAt(Vec3(5, 5, -500), Vec3(5, 5, 5), Vec3(0, 1, 0)), opt())), 0);
}

TEST_P(DRRRayCasterSampling, RotatingVolumeAndCameraTogetherChangesNothing) { // Docs/Algorithms.md 7.d
  const CArmCamera cam = torsoCamera();
  const Mat4 pose = torsoPose();
  const cv::Mat ref = castDrr(torso(), cam, pose, opt());
  // G moves the whole scene: new direction G_R D, new origin G(origin); the camera follows
  // (T' = T G^-1). Only the matrices change, not the voxel data.
  const Mat4 G = makeRigid(rotationFromEulerXYZ(Vec3(0.4, -1.1, 2.3)), Vec3(35, -80, 12));
  const VolumeF mu = torso().toVolume();
  VolumeF moved = mu;
  moved.direction = G.topLeftCorner<3, 3>() * mu.direction;
  moved.origin = transformPoint(G, mu.origin);
  const AttenuationVolume mv = AttenuationVolume::fromMu(moved);
  const cv::Mat rot = castDrr(mv, cam, pose * invertRigid(G), opt());
  EXPECT_LT(maxAbsDiff(rot, ref), 1e-4 * maxValue(ref));

  // The same torso voxelised on a physically rotated grid (new samples, same object):
  // equal within interpolation error. This catches a direction matrix used transposed.
  const Mat3 D = rotationFromEulerXYZ(Vec3(0.0, 0.0, 0.6));
  const AttenuationVolume turned = AttenuationVolume::fromMu(torsoLikeMu({120, 96, 100}, Vec3(1.5, 1.5, 1.5), D));
  const Mat4 G2 = makeRigid(D, Vec3::Zero());
  const cv::Mat t2 = castDrr(turned, cam, pose * invertRigid(G2), opt());
  EXPECT_LT(relativeRms(t2, ref), 0.01);
  // With the transpose instead (the classic mistake) the images differ clearly.
  const cv::Mat wrong = castDrr(turned, cam, pose * G2, opt());
  EXPECT_GT(relativeRms(wrong, ref), 0.05);
}

TEST_P(DRRRayCasterSampling, PermutedAxisStorageIsTheSameObject) {
  // Store the torso with axes (i, j, k) -> (k, -i, j): direction columns are signed unit
  // vectors, the data are transposed; the DRR for the same pose must not change.
  const VolumeF a = torso().toVolume();
  const auto& n = a.size;
  VolumeF b({n[2], n[0], n[1]}, Vec3(a.spacing.z(), a.spacing.x(), a.spacing.y()), Vec3::Zero());
  Mat3 D;
  D.col(0) = a.direction.col(2);
  D.col(1) = -a.direction.col(0);
  D.col(2) = a.direction.col(1);
  b.direction = D;
  // b's index (p, q, r) holds a's voxel (i, j, k) = (n0 - 1 - q, r, p).
  for (int r = 0; r < n[1]; ++r)
    for (int q = 0; q < n[0]; ++q)
      for (int p = 0; p < n[2]; ++p) b.at(p, q, r) = a.at(n[0] - 1 - q, r, p);
  b.origin = a.physicalPoint(Vec3(n[0] - 1, 0, 0));
  const AttenuationVolume vb = AttenuationVolume::fromMu(b);
  const CArmCamera cam = torsoCamera();
  const cv::Mat ref = castDrr(torso(), cam, torsoPose(), opt());
  EXPECT_LT(maxAbsDiff(castDrr(vb, cam, torsoPose(), opt()), ref), 1e-4 * maxValue(ref));
  EXPECT_LT(maxAbsDiff(siddonDrr(vb, cam, torsoPose()), siddonDrr(torso(), cam, torsoPose())), 1e-4 * maxValue(ref));
}

TEST_P(DRRRayCasterSampling, LevelDrrMatchesBlockAverageOfFullResolution) {
  const CArmCamera full(192, 160, 1000.0, Vec2(1.2, 1.3), Vec2(97.3, 78.1));
  const Mat4 pose = torsoPose();
  const cv::Mat ref = castDrr(torso(), full, pose, opt());
  // Bounds about 2.5x what the point-vs-area difference is here; using the level's own
  // image centre as principal point instead of (c + 0.5)/k - 0.5 exceeds them 4-8x.
  const std::map<int, double> bound{{2, 0.003}, {4, 0.01}, {8, 0.03}};
  for (int k : {2, 4, 8}) {
    const CArmCamera lk = full.atLevel(k);
    const cv::Mat avg = blockAverage(ref, k);
    const cv::Mat drr = castDrr(torso(), lk, pose, opt());
    ASSERT_EQ(drr.cols, avg.cols);
    ASSERT_EQ(drr.rows, avg.rows);
    EXPECT_LT(relativeRms(drr, avg), bound.at(k)) << "level " << k;
  }
  // A coarse (block-averaged) volume for the coarse levels stays close too.
  AttenuationOptions o;
  o.downsample = {2, 2, 2};
  const AttenuationVolume coarse = AttenuationVolume::fromMu(torso().toVolume(), o);
  EXPECT_EQ(coarse.size()[0], 60);
  EXPECT_DOUBLE_EQ(coarse.spacing().x(), 3.0);
  const cv::Mat avg4 = blockAverage(ref, 4);
  EXPECT_LT(relativeRms(castDrr(coarse, full.atLevel(4), pose, opt()), avg4), 0.015);
}

TEST(DRRRayCaster, VoxelPlanesAlongEveryAxisAndDirection) {
  // Views along +-x (planes of x: no x-neighbour pairs, the single-gather path), +-y and
  // +-z, tilted a little: each agrees with the exact tracer, in every kernel.
  const CArmCamera cam(64, 56, 1000.0, Vec2(2.4, 2.6), Vec2(30.2, 29.7));
  const Vec3 target(4, -2, 6);
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      Vec3 from = target + Vec3(25, -18, 12);
      from[axis] = sign * 560.0;
      const Vec3 up = axis == 2 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
      const Mat4 pose = lookAt(from, target, up);
      RayCastOptions o;
      o.sampling = RaySampling::VoxelPlanes;
      const RayCastPlan plan = planRayCast(torso(), cam, pose, o);
      ASSERT_EQ(plan.sampling, RaySampling::VoxelPlanes) << axis;
      EXPECT_EQ(plan.planeAxis, axis);
      EXPECT_GT(plan.stepMm, 1.5); // the torso's 1.5 mm planes, slightly oblique
      EXPECT_LT(plan.stepMm, 1.56);
      // Same field as finely sampled uniform marching (0.3 mm): the plane samples must
      // reproduce it closely; the exact tracer's field differs at edges (see above).
      RayCastOptions fine;
      fine.stepMm = 0.3;
      const cv::Mat uniform = castDrr(torso(), cam, pose, fine);
      o.kernel = SimdKernel::Scalar;
      const cv::Mat ref = castDrr(torso(), cam, pose, o);
      EXPECT_LT(relativeRms(ref, uniform), 0.001) << "axis " << axis << " sign " << sign;
      EXPECT_LT(relativeRms(ref, siddonDrr(torso(), cam, pose)), 0.015) << "axis " << axis << " sign " << sign;
      for (SimdKernel k : {SimdKernel::AVX2, SimdKernel::AVX512}) {
        if (!simdKernelSupported(k)) continue;
        o.kernel = k;
        EXPECT_LT(maxAbsDiff(castDrr(torso(), cam, pose, o), ref), 1e-5 * maxValue(ref))
            << simdKernelName(k) << " axis " << axis << " sign " << sign;
      }
    }
  }
}

TEST(DRRRayCaster, VoxelPlanesFallsBackToUniformForAVeryWideCone) {
  // A 140-degree cone: the corner rays cross the principal axis' planes too obliquely.
  const CArmCamera wide(40, 40, 100.0, Vec2(14, 14));
  const Mat4 pose = lookAt(Vec3(0, -600, 0), Vec3(0, 0, 0), Vec3(0, 0, 1));
  RayCastOptions o;
  o.sampling = RaySampling::VoxelPlanes;
  const RayCastPlan plan = planRayCast(torso(), wide, pose, o);
  EXPECT_EQ(plan.sampling, RaySampling::Uniform);
  EXPECT_DOUBLE_EQ(plan.stepMm, 1.5);
  RayCastOptions u;
  EXPECT_EQ(maxAbsDiff(castDrr(torso(), wide, pose, o), castDrr(torso(), wide, pose, u)), 0.0);
}

TEST(DRRRayCaster, BadInputThrows) {
  const CArmCamera cam = torsoCamera();
  const Mat4 pose = torsoPose();
  EXPECT_THROW(castDrr(AttenuationVolume(), cam, pose), InputError);
  EXPECT_THROW(castDrr(torso(), CArmCamera(), pose), InputError);
  Mat4 bad = pose;
  bad(0, 1) += 0.1; // shear
  EXPECT_THROW(castDrr(torso(), cam, bad), InputError);
  bad = pose;
  bad(2, 3) = NAN;
  EXPECT_THROW(castDrr(torso(), cam, bad), InputError);
  Mat4 mirror = pose;
  mirror.row(0) *= -1; // det -1
  EXPECT_THROW(castDrr(torso(), cam, mirror), InputError);
  for (double s : {0.0, -1.0, double(NAN), double(INFINITY), 1e-6}) {
    RayCastOptions o;
    o.stepMm = s;
    EXPECT_THROW(castDrr(torso(), cam, pose, o), InputError) << s;
    o.sampling = RaySampling::VoxelPlanes;
    EXPECT_THROW(castDrr(torso(), cam, pose, o), InputError) << s;
  }
  // Focal spot inside the CT.
  EXPECT_THROW(castDrr(torso(), cam, lookAt(Vec3(10, 5, 0), Vec3(10, 500, 0), Vec3(0, 0, 1))), InputError);
  RayCastOptions o;
  o.mask = cv::Mat(cam.height(), cam.width() + 1, CV_8U, cv::Scalar(1));
  EXPECT_THROW(castDrr(torso(), cam, pose, o), InputError);
  o.mask = cv::Mat(cam.height(), cam.width(), CV_32F, cv::Scalar(1));
  EXPECT_THROW(castDrr(torso(), cam, pose, o), InputError);
  // Preparing the volume.
  VolumeF ct({4, 4, 4}, Vec3(1, 1, 1), Vec3::Zero());
  EXPECT_THROW(AttenuationVolume::fromCT(VolumeF()), InputError);
  AttenuationOptions ao;
  ao.downsample = {1, 0, 1};
  EXPECT_THROW(AttenuationVolume::fromCT(ct, ao), InputError);
  ao = AttenuationOptions();
  ao.muWater = -0.02;
  EXPECT_THROW(AttenuationVolume::fromCT(ct, ao), InputError);
  ct.at(1, 2, 3) = NAN;
  EXPECT_THROW(AttenuationVolume::fromCT(ct), InputError);
  ct.at(1, 2, 3) = -0.5f;
  EXPECT_NO_THROW(AttenuationVolume::fromCT(ct));
  EXPECT_THROW(AttenuationVolume::fromMu(ct), InputError); // negative mu
  VolumeF skewed = ct;
  skewed.at(1, 2, 3) = 0;
  skewed.direction(0, 1) = 0.5;
  EXPECT_THROW(AttenuationVolume::fromCT(skewed), InputError);
}

TEST(DRRAttenuation, HounsfieldToMu) {
  EXPECT_FLOAT_EQ(huToMu(0.0f), 0.0194f);
  EXPECT_FLOAT_EQ(huToMu(1000.0f, 0.02), 0.04f);
  EXPECT_EQ(huToMu(-1000.0f), 0.0f);
  EXPECT_EQ(huToMu(-1024.0f), 0.0f);
  EXPECT_FLOAT_EQ(huToMu(-500.0f, 0.022), 0.011f);
  VolumeF ct({3, 2, 2}, Vec3(1, 2, 3), Vec3(5, 6, 7));
  ct.voxels = {-1000, 0, 1000, -2000, 500, 0, 0, 0, 0, 0, 0, 100};
  const AttenuationVolume a = AttenuationVolume::fromCT(ct);
  EXPECT_FLOAT_EQ(a.mu(1, 0, 0), 0.0194f);
  EXPECT_FLOAT_EQ(a.mu(2, 0, 0), 0.0388f);
  EXPECT_EQ(a.mu(0, 1, 0), 0.0f);
  EXPECT_EQ(a.mu(-1, 0, 0), 0.0f);
  EXPECT_EQ(a.mu(3, 0, 0), 0.0f);
}

TEST(DRRAttenuation, BlockAverageKeepsMassAndCentres) {
  // 5 x 4 x 3 grid, factor (2, 3, 2): 3 x 2 x 2 coarse voxels, partial blocks count air.
  VolumeF mu({5, 4, 3}, Vec3(0.5, 1.0, 2.0), Vec3(10, 20, 30), rotationFromEulerXYZ(Vec3(0.1, 0.2, 0.3)));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(0.0f, 0.05f);
  double mass = 0;
  for (float& x : mu.voxels) mass += (x = uni(rng));
  AttenuationOptions o;
  o.downsample = {2, 3, 2};
  const AttenuationVolume c = AttenuationVolume::fromMu(mu, o);
  EXPECT_EQ(c.size(), (std::array<int, 3>{3, 2, 2}));
  EXPECT_TRUE(c.spacing().isApprox(Vec3(1.0, 3.0, 4.0)));
  EXPECT_TRUE(c.direction().isApprox(mu.direction));
  // Coarse voxel 0's centre = mean of the fine centres of its full block.
  EXPECT_TRUE(c.physicalPoint(Vec3::Zero()).isApprox(mu.physicalPoint(Vec3(0.5, 1.0, 0.5)), 1e-12));
  double cm = 0;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) cm += c.mu(i, j, k) * 12.0;
  EXPECT_NEAR(cm, mass, 1e-4 * mass);
  const double v000 =
      (mu.at(0, 0, 0) + mu.at(1, 0, 0) + mu.at(0, 1, 0) + mu.at(1, 1, 0) + mu.at(0, 2, 0) + mu.at(1, 2, 0) +
       mu.at(0, 0, 1) + mu.at(1, 0, 1) + mu.at(0, 1, 1) + mu.at(1, 1, 1) + mu.at(0, 2, 1) + mu.at(1, 2, 1)) /
      12.0;
  EXPECT_NEAR(c.mu(0, 0, 0), v000, 1e-7);
  // The last block along i holds one fine voxel of two along i, so 6 of 12 real voxels.
  const double v200 =
      (mu.at(4, 0, 0) + mu.at(4, 1, 0) + mu.at(4, 2, 0) + mu.at(4, 0, 1) + mu.at(4, 1, 1) + mu.at(4, 2, 1)) / 12.0;
  EXPECT_NEAR(c.mu(2, 0, 0), v200, 1e-7);
  // The non-zero box covers the whole coarse grid here, and an all-air volume has none.
  EXPECT_EQ(c.nonZeroBox().hi, (std::array<int, 3>{2, 1, 1}));
  EXPECT_TRUE(AttenuationVolume::fromMu(VolumeF({3, 3, 3}, Vec3(1, 1, 1), Vec3::Zero())).nonZeroBox().empty());
}
