#pragma once
// The 6 pose parameters the optimisers move (Docs/Algorithms.md §9, xreg's SE3OptVarsLieAlg
// with CamAlignRefFrameWithCurPose).
//
// A correction D is applied to a reference pose T_ref = T_Patient^Source in a frame whose
// axes are those of the Source (camera) frame and whose origin is the centre of rotation c,
// the CT volume's centre expressed in Source coordinates (c = T_ref * centre_Patient):
//   T_Patient^Source(delta) = A^-1 * M(delta) * A * T_ref,   A = translation(-c),
// so x_Source' = c + R (x_Source - c) + t. Rotations pivot about the anatomy; the third
// translation is along the principal ray (depth, poorly observed from one view), which
// is why the per-axis scales / sigma / bounds differ.
//
// delta = (w, v): w in rad, v in mm. M(delta) by kind:
//   Se3            M = se3Exp(w, v): translation V(w) v (xreg's choice; v is not plain mm
//                  once w != 0)
//   RotationVector M = [rotationFromVector(w) | v]: v is the plain translation in mm
//   EulerXYZ       M = [rotationFromEulerXYZ(w) | v] (R = Rz Ry Rx), v plain mm
//
// Scales: the optimisers work on u = delta ./ scales (dimensionless), so a unit step is
// `scale_i` rad or mm on axis i; pass e.g. the CMA-ES sigmas or the BOBYQA half-widths.
#include "Geometry/RigidTransform.h"

#include <Eigen/Core>

#include <string>

namespace mtfn {

enum class PoseParameterKind { Se3, RotationVector, EulerXYZ };

std::string toString(PoseParameterKind kind);

class PoseParameterization {
public:
  /// referencePatientToSource: T_Patient^Source of the current estimate (rigid);
  /// centrePatient: the centre of rotation in Patient (CT LPS) mm, normally the volume's
  /// centre; scales: > 0, finite (rad for 0..2, mm for 3..5). Throws InputError otherwise.
  PoseParameterization(const Mat4& referencePatientToSource, const Vec3& centrePatient,
                       PoseParameterKind kind = PoseParameterKind::Se3, const Vec6& scales = Vec6::Ones());

  /// T_Patient^Source for a correction delta (rad, mm). delta = 0 gives the reference.
  Mat4 patientToSource(const Vec6& delta) const;
  /// The correction that produces a pose (inverse of patientToSource; rotation angle of the
  /// correction < pi, and |ry| < pi/2 for EulerXYZ). Throws InputError for a non-rigid pose.
  Vec6 delta(const Mat4& patientToSource) const;

  /// Optimiser units <-> physical units: delta = u .* scales.
  Vec6 toScaled(const Vec6& delta) const { return delta.cwiseQuotient(scales_); }
  Vec6 fromScaled(const Vec6& u) const { return u.cwiseProduct(scales_); }
  /// patientToSource(fromScaled(u)) for an optimiser's vector (size 6; InputError otherwise).
  Mat4 patientToSourceScaled(const Eigen::VectorXd& u) const;

  const Mat4& reference() const { return reference_; }
  /// The centre of rotation in Source coordinates (mm).
  const Vec3& centreSource() const { return centreSource_; }
  const Vec3& centrePatient() const { return centrePatient_; }
  PoseParameterKind kind() const { return kind_; }
  const Vec6& scales() const { return scales_; }

private:
  Mat4 reference_;
  Vec3 centrePatient_, centreSource_;
  PoseParameterKind kind_;
  Vec6 scales_;
};

} // namespace mtfn
