// Oracles of Docs/Algorithms.md §9 for the optimisers' pose parameters.
#include "Core/Error.h"
#include "Registration/PoseParameterization.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using namespace mtfn;

/// A typical reference pose: CT about 600 mm in front of the source, rotated.
Mat4 referencePose() { return makeRigid(rotationFromEulerXYZ(Vec3(0.3, -0.5, 1.2)), Vec3(12.0, -30.0, 640.0)); }
const Vec3 kCentre(105.0, -80.0, 42.0); // volume centre, Patient mm

const PoseParameterKind kKinds[] = {PoseParameterKind::Se3, PoseParameterKind::RotationVector,
                                    PoseParameterKind::EulerXYZ};

TEST(RegistrationPose, ZeroParametersGiveTheReference) {
  for (PoseParameterKind k : kKinds) {
    const PoseParameterization p(referencePose(), kCentre, k);
    EXPECT_LT((p.patientToSource(Vec6::Zero()) - referencePose()).norm(), 1e-12) << toString(k);
    EXPECT_LT(p.delta(referencePose()).norm(), 1e-12) << toString(k);
    EXPECT_LT((p.centreSource() - transformPoint(referencePose(), kCentre)).norm(), 1e-12);
  }
}

TEST(RegistrationPose, RoundTrips) {
  std::srand(7);
  for (PoseParameterKind k : kKinds)
    for (int trial = 0; trial < 50; ++trial) {
      Vec6 d = Vec6::Random();
      d.head<3>() *= 1.2; // rad (|w| < pi; |ry| < pi/2 for Euler)
      d.tail<3>() *= 80;  // mm
      const PoseParameterization p(referencePose(), kCentre, k);
      const Mat4 T = p.patientToSource(d);
      EXPECT_TRUE(isRigid(T, 1e-12));
      EXPECT_LT((p.delta(T) - d).norm(), 1e-10) << toString(k) << " trial " << trial;
      EXPECT_LT((p.patientToSource(p.delta(T)) - T).norm(), 1e-10);
    }
}

TEST(RegistrationPose, RotationPivotsAboutTheVolumeCentreInSourceAxes) {
  for (PoseParameterKind k : kKinds) {
    const PoseParameterization p(referencePose(), kCentre, k);
    Vec6 d = Vec6::Zero();
    d.head<3>() << 0.2, -0.1, 0.35;
    const Mat4 T = p.patientToSource(d);
    // Oracle 9.b: the centre's Source coordinates do not move.
    EXPECT_LT((transformPoint(T, kCentre) - p.centreSource()).norm(), 1e-10) << toString(k);
    // Any other point turns about it by R, with R acting in Source axes.
    const Mat3 R =
        k == PoseParameterKind::EulerXYZ ? rotationFromEulerXYZ(d.head<3>()) : rotationFromVector(d.head<3>());
    const Vec3 q(-20.0, 55.0, 130.0);
    const Vec3 before = transformPoint(referencePose(), q), after = transformPoint(T, q);
    EXPECT_LT((after - (p.centreSource() + R * (before - p.centreSource()))).norm(), 1e-10) << toString(k);
  }
}

TEST(RegistrationPose, TranslationsAreAlongSourceAxes) {
  // Plain-translation kinds: v moves every point by v in Source coordinates (v_z = depth).
  for (PoseParameterKind k : {PoseParameterKind::RotationVector, PoseParameterKind::EulerXYZ}) {
    const PoseParameterization p(referencePose(), kCentre, k);
    Vec6 d = Vec6::Zero();
    d.tail<3>() << 1.0, -2.0, 30.0;
    const Vec3 q(3.0, 4.0, 5.0);
    EXPECT_LT((transformPoint(p.patientToSource(d), q) - transformPoint(referencePose(), q) - d.tail<3>()).norm(),
              1e-10);
  }
  // Se3: exp of the twist about the centre; with w = 0 it is the same plain translation,
  // with w != 0 it equals A^-1 exp(delta^) A T_ref written out.
  const PoseParameterization p(referencePose(), kCentre, PoseParameterKind::Se3);
  Vec6 d;
  d << 0.1, 0.2, -0.3, 4.0, -5.0, 20.0;
  const Mat4 A = makeTranslation(-p.centreSource());
  const Mat4 expected = invertRigid(A) * se3Exp(d) * A * referencePose();
  EXPECT_LT((p.patientToSource(d) - expected).norm(), 1e-10);
}

TEST(RegistrationPose, ScalesMapOptimiserUnits) {
  Vec6 s;
  s << 15 * M_PI / 180, 15 * M_PI / 180, 30 * M_PI / 180, 50, 50, 100; // xreg's CMA-ES sigmas
  const PoseParameterization p(referencePose(), kCentre, PoseParameterKind::Se3, s);
  Vec6 u;
  u << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6;
  EXPECT_LT((p.fromScaled(u) - u.cwiseProduct(s)).norm(), 1e-15);
  EXPECT_LT((p.toScaled(p.fromScaled(u)) - u).norm(), 1e-15);
  EXPECT_LT((p.patientToSourceScaled(Eigen::VectorXd(u)) - p.patientToSource(u.cwiseProduct(s))).norm(), 1e-12);
  EXPECT_THROW(p.patientToSourceScaled(Eigen::VectorXd::Zero(5)), InputError);
}

TEST(RegistrationPose, RefusesBadInput) {
  Mat4 bad = referencePose();
  bad(0, 0) *= 1.1;
  EXPECT_THROW(PoseParameterization(bad, kCentre), InputError);
  Vec6 s = Vec6::Ones();
  s[4] = 0;
  EXPECT_THROW(PoseParameterization(referencePose(), kCentre, PoseParameterKind::Se3, s), InputError);
  const PoseParameterization p(referencePose(), kCentre);
  EXPECT_THROW(p.delta(bad), InputError);
}

} // namespace
