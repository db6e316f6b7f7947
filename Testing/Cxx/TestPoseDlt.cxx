// Normalised DLT, its decomposition and PnP (Docs/Algorithms.md oracles 4.a-4.d, 5.a-5.b).
#include "Core/Error.h"
#include "Pose/Hungarian.h"
#include "Pose/PnP.h"
#include "Pose/ProjectionDlt.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

namespace {

const CArmCamera kDeepFluoroLike(1017, 1017, 1020.0, Vec2(0.194, 0.194)); // f = 5257.7 px, c = 508

struct Views {
  std::vector<Vec2> uv;
  std::vector<Vec3> X;
};

Views project(const FrameDefinition& f, const CArmCamera& cam, const Mat4& T, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> N;
  Views v;
  for (const auto& fid : f.fiducials) {
    v.X.push_back(fid.center);
    v.uv.push_back(cam.project(T, fid.center) + sigma * Vec2(N(rng), N(rng)));
  }
  return v;
}

/// A pose with the frame about 800 mm from the source, near the principal ray, turned up
/// to 25 degrees about its own centre (Docs/Algorithms.md 4.a).
Mat4 poseAt800(std::mt19937_64& rng) {
  return makeTranslation(Vec3(0, 0, 800)) * test::perturbation(rng, 25, 0) * test::perturbation(rng, 0, 15) *
         makeTranslation(Vec3(0, 0, -20));
}

} // namespace

TEST(Dlt, ExactRecoveryAndDecomposition) {
  std::mt19937_64 rng(1);
  const FrameDefinition f = test::bundledFrame();
  for (int trial = 0; trial < 50; ++trial) {
    const Mat4 T = makeTranslation(Vec3(0, 0, 800)) * test::perturbation(rng, 30, 20);
    const Views v = project(f, kDeepFluoroLike, T, 0, rng);
    const DltResult r = estimateProjectionDlt(v.uv, v.X);
    const Mat34 P = kDeepFluoroLike.projectionMatrix(T);
    EXPECT_LT((r.P / r.P.norm() - P / P.norm()).norm(), 1e-9);
    EXPECT_LT(r.rmsPx, 1e-6);
    const CameraDecomposition d = decomposeProjection(r.P, v.X[0]);
    EXPECT_FALSE(d.mirrored);
    EXPECT_LT((d.K - kDeepFluoroLike.K()).norm() / kDeepFluoroLike.K().norm(), 1e-6);
    EXPECT_LT((d.R - T.topLeftCorner<3, 3>()).norm(), 1e-6);
    EXPECT_LT((d.t - T.topRightCorner<3, 1>()).norm() / 800, 1e-6);
    // The decomposition reproduces P up to scale, and -P decomposes the same.
    const CameraDecomposition e = decomposeProjection(-r.P, v.X[0]);
    EXPECT_LT((e.R - d.R).norm(), 1e-9);
  }
}

TEST(Dlt, NoiseResidualMatchesTheLeastSquaresExpectation) {
  // sigma = 0.5 px: after refinement the per-point RMS ~ sqrt(2) * 0.5 * sqrt(1 - 11 / 38) = 0.596 px.
  std::mt19937_64 rng(2);
  const FrameDefinition f = test::bundledFrame();
  double sumSq = 0, linearSumSq = 0;
  const int trials = 1000;
  for (int t = 0; t < trials; ++t) {
    const Views v = project(f, kDeepFluoroLike, poseAt800(rng), 0.5, rng);
    const DltResult r = estimateProjectionDlt(v.uv, v.X);
    sumSq += r.rmsPx * r.rmsPx;
    linearSumSq += r.linearRmsPx * r.linearRmsPx;
  }
  const double expected = std::sqrt(2.0) * 0.5 * std::sqrt(1 - 11.0 / 38.0);
  EXPECT_NEAR(std::sqrt(sumSq / trials), expected, 0.1 * expected);
  EXPECT_GE(linearSumSq, sumSq); // the linear DLT is no better than the refined one
}

TEST(Dlt, MirroredImageIsReportedNotHidden) {
  std::mt19937_64 rng(4);
  const FrameDefinition f = test::bundledFrame();
  const Views v = project(f, kDeepFluoroLike, poseAt800(rng), 0, rng);
  Views m = v;
  for (auto& p : m.uv) p.x() = 1016 - p.x(); // image stored flipped in u
  const DltResult r = estimateProjectionDlt(m.uv, m.X);
  EXPECT_TRUE(decomposeProjection(r.P, m.X[0]).mirrored);
  EXPECT_FALSE(decomposeProjection(estimateProjectionDlt(v.uv, v.X).P, v.X[0]).mirrored);
}

TEST(Dlt, RefusesDegenerateInput) {
  std::mt19937_64 rng(5);
  const FrameDefinition f = test::bundledFrame();
  const Views v = project(f, kDeepFluoroLike, poseAt800(rng), 0.2, rng);
  // All on one layer: coplanar.
  Views flat;
  for (size_t i = 0; i < v.X.size(); ++i)
    if (f.fiducials[i].layer == Fiducial::Layer::Bottom) {
      flat.uv.push_back(v.uv[i]);
      flat.X.push_back(v.X[i]);
    }
  EXPECT_THROW(estimateProjectionDlt(flat.uv, flat.X), ProcessingError);
  // Five points.
  EXPECT_THROW(estimateProjectionDlt({v.uv.begin(), v.uv.begin() + 5}, {v.X.begin(), v.X.begin() + 5}),
               ProcessingError);
  // NaN.
  Views bad = v;
  bad.uv[3].x() = std::nan("");
  EXPECT_THROW(estimateProjectionDlt(bad.uv, bad.X), ProcessingError);
  // PnP: three points are refused, coplanar four are fine.
  EXPECT_THROW(solvePnP({v.uv.begin(), v.uv.begin() + 3}, {v.X.begin(), v.X.begin() + 3}, kDeepFluoroLike),
               ProcessingError);
  EXPECT_NO_THROW(
      solvePnP({flat.uv.begin(), flat.uv.begin() + 4}, {flat.X.begin(), flat.X.begin() + 4}, kDeepFluoroLike));
}

TEST(PnP, RecoversThePoseUnderNoise) {
  // Docs/Algorithms.md 5.a: sigma 0.3 px, rotation within 0.05 deg, in-plane within 0.1 mm,
  // depth < 1 mm RMS.
  std::mt19937_64 rng(6);
  const FrameDefinition f = test::bundledFrame();
  double depthSq = 0, worstRot = 0, worstInPlane = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    const Mat4 T = poseAt800(rng);
    const Views v = project(f, kDeepFluoroLike, T, 0.3, rng);
    const PnPResult r = solvePnP(v.uv, v.X, kDeepFluoroLike);
    const Mat3 dR = r.XToSource.topLeftCorner<3, 3>() * T.topLeftCorner<3, 3>().transpose();
    worstRot = std::max(worstRot, rotationAngle(dR) * 180 / M_PI);
    // Error of the frame's centre: in-plane (x, y of Source) and depth.
    const Vec3 c(0, 0, 20);
    const Vec3 e = transformPoint(r.XToSource, c) - transformPoint(T, c);
    worstInPlane = std::max(worstInPlane, e.head<2>().norm());
    depthSq += e.z() * e.z();
  }
  EXPECT_LT(worstRot, 0.05 * 4); // 0.05 deg is the typical error; bound the worst of 300 trials at 4x
  EXPECT_LT(worstInPlane, 0.1);
  EXPECT_LT(std::sqrt(depthSq / trials), 1.0);
}

TEST(PnP, AgreesWithTheDltDecomposition) {
  // Without noise the two agree exactly. With noise the DLT's 11 parameters trade the
  // principal point against the rotation over this small (60 mm) object, so its R and f
  // scatter by degrees and percent: the reason 3D navigation uses PnP with the nominal K.
  std::mt19937_64 rng(7);
  const FrameDefinition f = test::bundledFrame();
  double rotSq = 0, sidSq = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const Mat4 T = poseAt800(rng);
    const Views exact = project(f, kDeepFluoroLike, T, 0, rng);
    const Mat3 Re = decomposeProjection(estimateProjectionDlt(exact.uv, exact.X).P, exact.X[0]).R;
    EXPECT_LT(
        rotationAngle(solvePnP(exact.uv, exact.X, kDeepFluoroLike).XToSource.topLeftCorner<3, 3>() * Re.transpose()),
        1e-6); // acos near 1 resolves about 1e-8 rad
    const Views v = project(f, kDeepFluoroLike, T, 0.3, rng);
    const Mat3 Rp = solvePnP(v.uv, v.X, kDeepFluoroLike).XToSource.topLeftCorner<3, 3>();
    const CameraDecomposition d = decomposeProjection(estimateProjectionDlt(v.uv, v.X).P, v.X[0]);
    const double a = rotationAngle(Rp * d.R.transpose()) * 180 / M_PI;
    rotSq += a * a;
    const double sid = d.K(0, 0) * 0.194;
    sidSq += (sid - 1020) * (sid - 1020);
  }
  std::cout << "DLT vs PnP at 0.3 px: rotation rms " << std::sqrt(rotSq / trials) << " deg, DLT SID rms error "
            << std::sqrt(sidSq / trials) << " mm\n";
  EXPECT_LT(std::sqrt(rotSq / trials), 3.0);
}

TEST(Hungarian, UnassignedCostStopsChainsOfShiftedPairs) {
  // Rows 0, 1 match columns 0, 1 nearly exactly; column 2 is a missing sphere near row 1,
  // row 2 a spurious blob near column 0. Maximum cardinality shifts the genuine pairs
  // (2->0, 0->1, 1->2); a finite cost for leaving a row out keeps them.
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd C(3, 3);
  C << 0.01, 4.0, inf, inf, 0.01, 4.0, 4.0, inf, inf;
  EXPECT_EQ(solveAssignment(C), (std::vector<int>{1, 2, 0}));
  EXPECT_EQ(solveAssignment(C, 1.0), (std::vector<int>{0, 1, -1}));
}

TEST(Hungarian, OptimalOnSmallProblemsAgainstBruteForce) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> U(0, 10);
  for (int t = 0; t < 200; ++t) {
    const int n = 1 + t % 5, m = 1 + (t / 5) % 6;
    Eigen::MatrixXd C(n, m);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) C(i, j) = U(rng) < 1.5 ? std::numeric_limits<double>::infinity() : U(rng);
    const std::vector<int> a = solveAssignment(C);
    // Brute force over all injective partial maps: most pairs first, then least cost.
    int bestCount = -1;
    double bestCost = 1e300;
    std::vector<int> cur(n, -1), used(m, 0);
    std::function<void(int, int, double)> rec = [&](int i, int count, double cost) {
      if (i == n) {
        if (count > bestCount || (count == bestCount && cost < bestCost - 1e-12)) {
          bestCount = count;
          bestCost = cost;
        }
        return;
      }
      rec(i + 1, count, cost);
      for (int j = 0; j < m; ++j)
        if (!used[j] && std::isfinite(C(i, j))) {
          used[j] = 1;
          rec(i + 1, count + 1, cost + C(i, j));
          used[j] = 0;
        }
    };
    rec(0, 0, 0);
    int count = 0;
    double cost = 0;
    std::vector<int> seen(m, 0);
    for (int i = 0; i < n; ++i)
      if (a[i] >= 0) {
        ASSERT_TRUE(std::isfinite(C(i, a[i])));
        ASSERT_EQ(seen[a[i]]++, 0);
        ++count;
        cost += C(i, a[i]);
      }
    EXPECT_EQ(count, bestCount);
    EXPECT_NEAR(cost, bestCost, 1e-9);
  }
}

// The jackknife sd of the DLT's SID is calibrated (Monte Carlo oracle): over 300 views of the
// 19 fiducials at 1 px noise (what raw-image detections scatter by) the sd of the implied SID
// across views matches the mean jackknife sd within a factor 1.5, and an SID that is right is
// called a mismatch (> 5 % and > 3 sd apart) in under 2 % of views; with 0.1 px noise a SID
// misread by 10 % is always called one.
TEST(ProjectionDlt, ImpliedSidUncertaintyIsCalibrated) {
  const FrameDefinition frame = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  std::mt19937_64 rng(31);
  std::vector<double> sids, sds;
  int oldRule = 0, newRule = 0;
  const int n = 300;
  for (int k = 0; k < n; ++k) {
    const Views v = project(frame, cam, test::randomView(rng, 20, 30), 1.0, rng);
    const DltSid s = dltImpliedSid(v.uv, v.X, cam.pixelSpacing());
    sids.push_back(s.sidMm);
    sds.push_back(s.sdMm);
    const double rel = std::abs(s.sidMm - cam.sid()) / cam.sid();
    oldRule += rel > 0.05;
    newRule += rel > 0.05 && rel > 3 * s.sdMm / cam.sid();
  }
  double mean = 0, ss = 0, meanSd = 0;
  for (double x : sids) mean += x / n;
  for (double x : sids) ss += (x - mean) * (x - mean);
  for (double x : sds) meanSd += x / n;
  const double sd = std::sqrt(ss / (n - 1));
  std::cout << "implied SID " << mean << " +- " << sd << " mm across views, mean jackknife sd " << meanSd
            << " mm; right SID called a mismatch: " << oldRule << " of " << n << " by 5 % alone, " << newRule
            << " with 3 sd\n";
  EXPECT_NEAR(mean, cam.sid(), 3 * sd / std::sqrt(double(n)) + 5); // unbiased within its standard error (+5 mm)
  EXPECT_GT(meanSd, sd / 1.5);
  EXPECT_LT(meanSd, sd * 1.5);
  EXPECT_LT(newRule, n / 50);

  const CArmCamera truth(1017, 1017, 1100.0, Vec2(0.29, 0.29)); // read 10 % short as 1000
  for (int k = 0; k < 20; ++k) {
    const Views v = project(frame, truth, test::randomView(rng, 20, 30), 0.1, rng);
    const DltSid s = dltImpliedSid(v.uv, v.X, truth.pixelSpacing());
    const double rel = std::abs(s.sidMm - cam.sid()) / cam.sid();
    EXPECT_TRUE(rel > 0.05 && rel > 3 * s.sdMm / cam.sid()) << s.sidMm << " +- " << s.sdMm;
  }
}
