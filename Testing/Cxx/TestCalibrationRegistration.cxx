// Paired-point registration (Docs/Algorithms.md §1): oracles 1.a-1.d, refusals, leave-one-out
// TRE and the units check.
#include "Calibration/PointRegistration.h"
#include "Core/Error.h"
#include "ITKLandmarkReference.h"

#include <gtest/gtest.h>
#include <Eigen/SVD>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

using namespace mtfn;

namespace {

Mat3 randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

std::vector<Vec3> randomPoints(std::mt19937& rng, int n, double cube) {
  std::uniform_real_distribution<double> u(-cube / 2, cube / 2);
  std::vector<Vec3> p(n);
  for (auto& x : p) x = Vec3(u(rng), u(rng), u(rng));
  return p;
}

std::vector<Vec3> mapped(const Mat4& T, const std::vector<Vec3>& p) {
  std::vector<Vec3> q;
  for (const Vec3& x : p) q.push_back(transformPoint(T, x));
  return q;
}

void addNoise(std::vector<Vec3>& p, std::mt19937& rng, double sigma) {
  std::normal_distribution<double> n(0, sigma);
  for (auto& x : p) x += Vec3(n(rng), n(rng), n(rng));
}

PointRegistrationOptions noLoo() {
  PointRegistrationOptions o;
  o.leaveOneOut = false;
  return o;
}

} // namespace

// 1.a: exact data, random pose: R to 1e-12 (Frobenius), t to 1e-10 mm.
TEST(CalibrationRegistration, ExactRecovery) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ut(-100, 100);
  for (int trial = 0; trial < 200; ++trial) {
    const Mat3 R = randomRotation(rng);
    const Vec3 t(ut(rng), ut(rng), ut(rng));
    const std::vector<Vec3> p = randomPoints(rng, 13, 100);
    const std::vector<Vec3> q = mapped(makeRigid(R, t), p);
    const PointRegistrationResult r = registerPoints(p, q);
    ASSERT_LT((r.movingToFixed.topLeftCorner<3, 3>() - R).norm(), 1e-12) << trial;
    ASSERT_LT((r.movingToFixed.topRightCorner<3, 1>() - t).norm(), 1e-10) << trial;
    EXPECT_LT(r.freMm, 1e-10);
    EXPECT_NEAR(r.scale, 1.0, 1e-12);
    EXPECT_FALSE(r.scaleSuspicious);
    ASSERT_EQ(r.treLeaveOneOutMm.size(), 13u);
    for (double e : r.treLeaveOneOutMm) EXPECT_LT(e, 1e-9);
    EXPECT_EQ(r.pointsUsed, 13);
  }
}

// 1.b: 4 nearly coplanar points with noise: the plain SVD solution V U^T is a reflection
// in some seeds; with D the result is always a rotation close to the truth.
TEST(CalibrationRegistration, ReflectionTrap) {
  int reflectionsWithoutD = 0;
  for (int seed = 0; seed < 1000; ++seed) {
    std::mt19937 rng(1000 + seed);
    // Corners of a 40 mm square, jittered: coplanar but never nearly collinear.
    std::uniform_real_distribution<double> u(-5, 5);
    std::vector<Vec3> p{{-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}};
    for (auto& x : p) x += Vec3(u(rng), u(rng), 0);
    const Mat3 R = randomRotation(rng);
    const Vec3 t(10, -20, 30);
    std::vector<Vec3> q = mapped(makeRigid(R, t), p);
    addNoise(p, rng, 0.5);
    addNoise(q, rng, 0.5);

    const PointRegistrationResult r = registerPoints(p, q, {}, noLoo());
    const Mat3 Rh = r.movingToFixed.topLeftCorner<3, 3>();
    ASSERT_NEAR(Rh.determinant(), 1.0, 1e-9) << seed;
    ASSERT_LT((Rh.transpose() * Rh - Mat3::Identity()).norm(), 1e-9) << seed;
    // Close to the truth: within a few degrees for 0.5 mm noise on a 40 mm square.
    ASSERT_LT(rotationAngle(Rh.transpose() * R), 0.2) << seed;

    // The same closed form without the reflection fix.
    Vec3 pm = Vec3::Zero(), qm = Vec3::Zero();
    for (int i = 0; i < 4; ++i) {
      pm += p[i] / 4;
      qm += q[i] / 4;
    }
    Mat3 H = Mat3::Zero();
    for (int i = 0; i < 4; ++i) H += (p[i] - pm) * (q[i] - qm).transpose();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(H), Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 plain = svd.matrixV() * svd.matrixU().transpose();
    if (plain.determinant() < 0) ++reflectionsWithoutD;
  }
  EXPECT_GT(reflectionsWithoutD, 0) << "the trap must actually be sprung in some seeds";
  std::cout << "[ reflection trap ] without D: det = -1 in " << reflectionsWithoutD << " of 1000 seeds\n";
}

// 1.c: mean FRE^2 = (1 - 2/N) FLE^2 with FLE^2 = 3 sigma^2 on each of the two noisy sets
// (Fitzpatrick et al. 1998: 3N residual components, 6 fitted parameters). For N = 13,
// sigma = 0.25 mm: FRE_rms = sqrt(11/13 * 6 * 0.0625) = 0.5634 mm.
TEST(CalibrationRegistration, FreStatisticsMatchTheClosedForm) {
  const double sigma = 0.25;
  for (int N : {13, 4}) {
    std::mt19937 rng(77 + N);
    double sumFre2 = 0;
    const int trials = 10000;
    for (int k = 0; k < trials; ++k) {
      std::vector<Vec3> p = randomPoints(rng, N, 100);
      std::vector<Vec3> q = mapped(makeRigid(randomRotation(rng), Vec3(5, 6, 7)), p);
      addNoise(p, rng, sigma);
      addNoise(q, rng, sigma);
      const double fre = registerPoints(p, q, {}, noLoo()).freMm;
      sumFre2 += fre * fre;
    }
    const double measured = std::sqrt(sumFre2 / trials);
    const double expected = std::sqrt((1.0 - 2.0 / N) * 6 * sigma * sigma);
    if (N == 13) {
      EXPECT_NEAR(expected, 0.5634, 5e-4); // the figure Docs/Algorithms.md quotes (0.56)
    }
    EXPECT_NEAR(measured / expected, 1.0, 0.05) << "N = " << N << ": FRE_rms " << measured << " vs " << expected;
    std::cout << "[ FRE statistics ] N = " << N << ": FRE_rms " << measured << " mm, closed form " << expected
              << " mm\n";
  }
}

// 1.d: an independent implementation (ITK's landmark initializer, Horn's quaternions)
// gives the same least-squares rigid transform to 1e-9.
TEST(CalibrationRegistration, AgreesWithITKLandmarkInitializer) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const int N = 4 + trial % 12;
    const Mat3 R = randomRotation(rng);
    const Vec3 t(30 * trial % 70 - 35, 12, -40);
    std::vector<Vec3> p = randomPoints(rng, N, 100);
    std::vector<Vec3> q = mapped(makeRigid(R, t), p);
    if (trial > 0) { // trial 0 is exact: it checks ITK's direction (from -> to)
      addNoise(p, rng, 0.3);
      addNoise(q, rng, 0.3);
    }
    std::vector<double> from, to;
    for (int i = 0; i < N; ++i)
      for (int k = 0; k < 3; ++k) {
        from.push_back(p[i][k]);
        to.push_back(q[i][k]);
      }
    double Ri[9], ti[3];
    ASSERT_TRUE(test::itkLandmarkRigid(from.data(), to.data(), N, Ri, ti));
    Mat3 Ritk;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Ritk(r, c) = Ri[3 * r + c];
    const Vec3 titk(ti[0], ti[1], ti[2]);
    if (trial == 0) {
      ASSERT_LT((Ritk - R).norm(), 1e-9);
      ASSERT_LT((titk - t).norm(), 1e-8);
    }
    const PointRegistrationResult r = registerPoints(p, q, {}, noLoo());
    EXPECT_LT((r.movingToFixed.topLeftCorner<3, 3>() - Ritk).norm(), 1e-9) << trial;
    EXPECT_LT((r.movingToFixed.topRightCorner<3, 1>() - titk).norm(), 1e-9) << trial;
  }
}

TEST(CalibrationRegistration, RefusesBadInput) {
  std::mt19937 rng(3);
  const std::vector<Vec3> p = randomPoints(rng, 5, 50);
  EXPECT_THROW(registerPoints({p[0], p[1]}, {p[0], p[1]}), InputError); // < 3 points
  EXPECT_THROW(registerPoints(p, {p[0], p[1], p[2]}), InputError);      // mismatched sizes
  std::vector<Vec3> bad = p;
  bad[2].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(registerPoints(bad, p), InputError); // non-finite
  EXPECT_THROW(registerPoints(p, bad), InputError);
  EXPECT_THROW(registerPoints(p, p, {1, 1, -1, 1, 1}), InputError); // negative weight
  EXPECT_THROW(registerPoints(p, p, {1, 1, 1}), InputError);        // weight count
  EXPECT_THROW(registerPoints(p, p, {1, 1, 0, 0, 0}), InputError);  // 2 weighted points
  // Collinear points: the rotation about their line is undetermined.
  std::vector<Vec3> line;
  for (int i = 0; i < 6; ++i) line.push_back(Vec3(1, 2, 3) + i * Vec3(10, 5, -3));
  try {
    registerPoints(line, mapped(makeTranslation(Vec3(1, 1, 1)), line));
    FAIL() << "collinear points were accepted";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  // All points in one place.
  EXPECT_THROW(registerPoints(std::vector<Vec3>(4, Vec3(1, 2, 3)), std::vector<Vec3>(4, Vec3(0, 0, 0))),
               ProcessingError);
}

TEST(CalibrationRegistration, WeightsLeaveOneOutAndUnits) {
  std::mt19937 rng(8);
  const Mat4 T = makeRigid(randomRotation(rng), Vec3(3, -4, 5));
  std::vector<Vec3> p = randomPoints(rng, 8, 100);
  std::vector<Vec3> q = mapped(T, p);
  addNoise(q, rng, 0.2);

  // Weight 2 is the same as the point given twice.
  std::vector<double> w(8, 1.0);
  w[3] = 2;
  std::vector<Vec3> p2 = p, q2 = q;
  p2.push_back(p[3]);
  q2.push_back(q[3]);
  EXPECT_LT((registerPoints(p, q, w).movingToFixed - registerPoints(p2, q2).movingToFixed).norm(), 1e-12);
  // Weight 0 takes a point out of the fit (but it still gets a residual).
  std::vector<Vec3> q3 = q;
  q3[5] += Vec3(30, 0, 0);
  std::vector<double> w0(8, 1.0);
  w0[5] = 0;
  const PointRegistrationResult r0 = registerPoints(p, q3, w0);
  EXPECT_EQ(r0.pointsUsed, 7);
  EXPECT_GT(r0.residualsMm[5], 25);
  EXPECT_LT(r0.freMm, 1.0);

  // A misplaced point: the leave-one-out error shows it better than its own residual,
  // because the full fit is pulled toward it.
  std::vector<Vec3> q4 = q;
  q4[2] += Vec3(0, 6, 0);
  const PointRegistrationResult r4 = registerPoints(p, q4);
  EXPECT_GT(r4.treLeaveOneOutMm[2], r4.residualsMm[2]);
  EXPECT_NEAR(r4.treLeaveOneOutMm[2], 6.0, 1.0);
  for (int i = 0; i < 8; ++i)
    if (i != 2) { EXPECT_LT(r4.treLeaveOneOutMm[i], r4.treLeaveOneOutMm[2]); }
  EXPECT_GT(r4.treLeaveOneOutRmsMm, r4.freMm);

  // Three points: no leave-one-out fit is possible.
  const PointRegistrationResult r3 = registerPoints({p[0], p[1], p[2]}, {q[0], q[1], q[2]});
  EXPECT_TRUE(std::isnan(r3.treLeaveOneOutRmsMm));

  // Units check: the moving set in metres instead of millimetres.
  std::vector<Vec3> metres;
  for (const Vec3& x : p) metres.push_back(x / 1000);
  const PointRegistrationResult rm = registerPoints(metres, q);
  EXPECT_TRUE(rm.scaleSuspicious);
  EXPECT_NEAR(rm.scale, 1000, 20);
  EXPECT_FALSE(registerPoints(p, q).scaleSuspicious);
}
