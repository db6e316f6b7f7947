// Rigid-transform utilities: round trips and closed forms.
#include "Geometry/RigidTransform.h"

#include <gtest/gtest.h>

#include <random>

using namespace mtfn;

namespace {
Mat3 randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> N;
  Eigen::Quaterniond q(N(rng), N(rng), N(rng), N(rng));
  return q.normalized().toRotationMatrix();
}
} // namespace

TEST(RigidTransform, InverseAndCompose) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-100, 100);
  for (int n = 0; n < 100; ++n) {
    const Mat4 A = makeRigid(randomRotation(rng), Vec3(U(rng), U(rng), U(rng)));
    const Mat4 B = makeRigid(randomRotation(rng), Vec3(U(rng), U(rng), U(rng)));
    EXPECT_LT((invertRigid(A) * A - Mat4::Identity()).norm(), 1e-12);
    EXPECT_LT((invertRigid(A * B) - invertRigid(B) * invertRigid(A)).norm(), 1e-11);
    EXPECT_LT((invertRigid(A) - A.inverse()).norm(), 1e-11);
    EXPECT_TRUE(isRigid(A * B));
  }
}

TEST(RigidTransform, ValidationNamesTheProblem) {
  Mat4 T = Mat4::Identity();
  EXPECT_EQ(rigidTransformProblem(T), "");
  T(0, 0) = 2;
  EXPECT_NE(rigidTransformProblem(T).find("orthonormal"), std::string::npos);
  T = Mat4::Identity();
  T(2, 2) = -1; // reflection: orthonormal but det -1
  EXPECT_NE(rigidTransformProblem(T).find("determinant"), std::string::npos);
  T = Mat4::Identity();
  T(1, 3) = std::nan("");
  EXPECT_NE(rigidTransformProblem(T).find("non-finite"), std::string::npos);
  T = Mat4::Identity();
  T(3, 0) = 0.5;
  EXPECT_NE(rigidTransformProblem(T).find("last row"), std::string::npos);
}

TEST(RigidTransform, EulerRoundTripAndClosedForm) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> A(-3.0, 3.0), B(-1.5, 1.5);
  for (int n = 0; n < 200; ++n) {
    const Vec3 e(A(rng), B(rng), A(rng));
    const Mat3 R = rotationFromEulerXYZ(e);
    EXPECT_LT((eulerXYZFromRotation(R) - e).norm(), 1e-9);
  }
  // Rz(90°) maps x to y.
  EXPECT_LT((rotationFromEulerXYZ(Vec3(0, 0, M_PI / 2)) * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-15);
  // Gimbal lock still reproduces the rotation.
  const Mat3 G = rotationFromEulerXYZ(Vec3(0.3, M_PI / 2, 0.1));
  EXPECT_LT((rotationFromEulerXYZ(eulerXYZFromRotation(G)) - G).norm(), 1e-9);
}

TEST(RigidTransform, RotationVectorRoundTrip) {
  std::mt19937 rng(5);
  for (int n = 0; n < 200; ++n) {
    const Mat3 R = randomRotation(rng);
    const Vec3 w = vectorFromRotation(R);
    EXPECT_LE(w.norm(), M_PI + 1e-12);
    EXPECT_LT((rotationFromVector(w) - R).norm(), 1e-10);
    EXPECT_NEAR(rotationAngle(R), w.norm(), 1e-9);
  }
  EXPECT_LT((rotationFromVector(Vec3::Zero()) - Mat3::Identity()).norm(), 1e-15);
}

TEST(RigidTransform, Se3ExpLogRoundTripAndPureTranslation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> W(-2.0, 2.0), V(-200, 200);
  for (int n = 0; n < 200; ++n) {
    Vec6 xi;
    xi << W(rng), W(rng), W(rng), V(rng), V(rng), V(rng);
    if (xi.head<3>().norm() > 3.0) continue;
    const Mat4 T = se3Exp(xi);
    EXPECT_TRUE(isRigid(T, 1e-9));
    EXPECT_LT((se3Log(T) - xi).norm(), 1e-8);
  }
  Vec6 t;
  t << 0, 0, 0, 1, 2, 3;
  EXPECT_LT((se3Exp(t) - makeTranslation(Vec3(1, 2, 3))).norm(), 1e-15);
  // Rotation th about z with v = (0, r th, 0): the closed-form translation V v, V the left
  // Jacobian of SO(3), is (-r (1 - cos th), r sin th, 0).
  const double th = 0.7, r = 50;
  Vec6 s;
  s << 0, 0, th, 0, r * th, 0;
  const Vec3 tr = se3Exp(s).topRightCorner<3, 1>();
  EXPECT_NEAR(tr.x(), -r * (1 - std::cos(th)), 1e-9);
  EXPECT_NEAR(tr.y(), r * std::sin(th), 1e-9);
}

TEST(RigidTransform, NearestRotationRepairsDrift) {
  std::mt19937 rng(2);
  const Mat3 R = randomRotation(rng);
  Mat3 M = R;
  M(0, 1) += 1e-4;
  const Mat3 C = nearestRotation(M);
  EXPECT_NEAR(C.determinant(), 1.0, 1e-12);
  EXPECT_LT((C - R).norm(), 2e-4);
  EXPECT_NEAR(nearestRotation(-Mat3::Identity()).determinant(), 1.0, 1e-12);
}
