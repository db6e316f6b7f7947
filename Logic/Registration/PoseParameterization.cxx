#include "Registration/PoseParameterization.h"

#include "Core/Error.h"

#include <cmath>

namespace mtfn {

std::string toString(PoseParameterKind kind) {
  switch (kind) {
    case PoseParameterKind::Se3: return "se3";
    case PoseParameterKind::RotationVector: return "rotation-vector";
    case PoseParameterKind::EulerXYZ: return "euler-xyz";
  }
  return "unknown";
}

PoseParameterization::PoseParameterization(const Mat4& reference, const Vec3& centrePatient, PoseParameterKind kind,
                                           const Vec6& scales)
    : reference_(reference), centrePatient_(centrePatient), kind_(kind), scales_(scales) {
  const std::string why = rigidTransformProblem(reference);
  if (!why.empty()) throw InputError("pose parameterisation: reference T_Patient^Source is not rigid: " + why);
  if (!centrePatient.allFinite()) throw InputError("pose parameterisation: centre of rotation not finite");
  for (int i = 0; i < 6; ++i)
    if (!(scales[i] > 0) || !std::isfinite(scales[i]))
      throw InputError("pose parameterisation: scales must be finite and > 0");
  centreSource_ = transformPoint(reference, centrePatient);
}

Mat4 PoseParameterization::patientToSource(const Vec6& d) const {
  Mat4 M;
  switch (kind_) {
    case PoseParameterKind::Se3: M = se3Exp(d); break;
    case PoseParameterKind::RotationVector: M = makeRigid(rotationFromVector(d.head<3>()), d.tail<3>()); break;
    case PoseParameterKind::EulerXYZ: M = makeRigid(rotationFromEulerXYZ(d.head<3>()), d.tail<3>()); break;
  }
  // A^-1 M A with A = translation(-c): x -> c + R (x - c) + t
  const Mat3 R = M.topLeftCorner<3, 3>();
  const Vec3 t = M.topRightCorner<3, 1>();
  const Mat4 D = makeRigid(R, centreSource_ + t - R * centreSource_);
  return D * reference_;
}

Mat4 PoseParameterization::patientToSourceScaled(const Eigen::VectorXd& u) const {
  if (u.size() != 6) throw InputError("pose parameterisation: expected 6 parameters, got " + std::to_string(u.size()));
  return patientToSource(fromScaled(Vec6(u)));
}

Vec6 PoseParameterization::delta(const Mat4& pose) const {
  const std::string why = rigidTransformProblem(pose);
  if (!why.empty()) throw InputError("pose parameterisation: pose is not rigid: " + why);
  const Mat4 D = pose * invertRigid(reference_);
  const Mat3 R = nearestRotation(D.topLeftCorner<3, 3>());
  // M = A D A^-1: same rotation, t = t_D + R c - c
  const Vec3 t = D.topRightCorner<3, 1>() + R * centreSource_ - centreSource_;
  Vec6 d = Vec6::Zero();
  switch (kind_) {
    case PoseParameterKind::Se3: return se3Log(makeRigid(R, t));
    case PoseParameterKind::RotationVector: d << vectorFromRotation(R), t; return d;
    case PoseParameterKind::EulerXYZ: d << eulerXYZFromRotation(R), t; return d;
  }
  return d;
}

} // namespace mtfn
