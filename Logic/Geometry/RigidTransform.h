#pragma once
// Rigid transforms as 4x4 homogeneous matrices, Plus style: T_B^A ("BToA") maps
// coordinates in frame B to frame A, x_A = T_B^A x_B (Docs/Conventions.md "Transforms"). Units: mm, rad.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace mtfn {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat34 = Eigen::Matrix<double, 3, 4>;

/// [R t; 0 1] from a rotation and a translation (mm).
Mat4 makeRigid(const Mat3& R, const Vec3& t);
Mat4 makeTranslation(const Vec3& t);

/// Inverse of a rigid transform, computed as [R^T, -R^T t] (exact for rigid input).
Mat4 invertRigid(const Mat4& T);

/// Apply T to a point (mm).
inline Vec3 transformPoint(const Mat4& T, const Vec3& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

/// Why T is not a rigid transform, or an empty string when it is: every entry finite,
/// last row (0 0 0 1), R^T R = I within `tol`, det R = +1 within `tol`.
std::string rigidTransformProblem(const Mat4& T, double tol = 1e-6);
inline bool isRigid(const Mat4& T, double tol = 1e-6) { return rigidTransformProblem(T, tol).empty(); }

/// Nearest rotation (SVD, det +1) to a 3x3 matrix; used to clean accumulated rounding.
Mat3 nearestRotation(const Mat3& M);

/// Rotation from Euler angles (rad), applied in the order x, then y, then z about fixed
/// axes: R = Rz(rz) * Ry(ry) * Rx(rx).
Mat3 rotationFromEulerXYZ(const Vec3& angles);
/// Inverse of rotationFromEulerXYZ; ry in [-pi/2, pi/2].
Vec3 eulerXYZFromRotation(const Mat3& R);

/// Rotation vector (axis * angle, rad) <-> rotation matrix (SO(3) exp/log).
Mat3 rotationFromVector(const Vec3& w);
Vec3 vectorFromRotation(const Mat3& R);

/// Angle of a rotation (rad, in [0, pi]).
double rotationAngle(const Mat3& R);

/// se(3) exponential: xi = [w (rad); v (mm)] -> T = [exp(w^), V v; 0 1].
Mat4 se3Exp(const Vec6& xi);
/// se(3) logarithm, inverse of se3Exp for rotation angles < pi.
Vec6 se3Log(const Mat4& T);

} // namespace mtfn
