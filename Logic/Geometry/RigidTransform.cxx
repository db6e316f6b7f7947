#include "Geometry/RigidTransform.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace mtfn {

namespace {
Mat3 skew(const Vec3& w) {
  Mat3 S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}
} // namespace

Mat4 makeRigid(const Mat3& R, const Vec3& t) {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = t;
  return T;
}

Mat4 makeTranslation(const Vec3& t) { return makeRigid(Mat3::Identity(), t); }

Mat4 invertRigid(const Mat4& T) {
  const Mat3 Rt = T.topLeftCorner<3, 3>().transpose();
  return makeRigid(Rt, -Rt * T.topRightCorner<3, 1>());
}

std::string rigidTransformProblem(const Mat4& T, double tol) {
  if (!T.allFinite()) return "contains a non-finite value";
  if (std::abs(T(3, 0)) > tol || std::abs(T(3, 1)) > tol || std::abs(T(3, 2)) > tol || std::abs(T(3, 3) - 1.0) > tol)
    return "last row is not (0 0 0 1)";
  const Mat3 R = T.topLeftCorner<3, 3>();
  const double orth = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (orth > tol) {
    std::ostringstream s;
    s << "rotation part is not orthonormal (max |R^T R - I| = " << orth << ")";
    return s.str();
  }
  const double det = R.determinant();
  if (std::abs(det - 1.0) > tol) {
    std::ostringstream s;
    s << "rotation part has determinant " << det << " (a reflection or scaling, not a rotation)";
    return s.str();
  }
  return {};
}

Mat3 nearestRotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Mat3 rotationFromEulerXYZ(const Vec3& a) {
  return (Eigen::AngleAxisd(a.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(a.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(a.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 eulerXYZFromRotation(const Mat3& R) {
  // R = Rz Ry Rx: R(2,0) = -sin(ry), R(2,1) = cos(ry) sin(rx), R(1,0) = cos(ry) sin(rz).
  const double cy = std::hypot(R(0, 0), R(1, 0));
  const double ry = std::atan2(-R(2, 0), cy);
  if (cy > 1e-9) return {std::atan2(R(2, 1), R(2, 2)), ry, std::atan2(R(1, 0), R(0, 0))};
  // Gimbal lock: only rx -/+ rz is defined; put it all in rx (rz = 0), where
  // R = Ry(+-90) Rx(rx) has R(1,1) = cos(rx), R(1,2) = -sin(rx).
  return {std::atan2(-R(1, 2), R(1, 1)), ry, 0.0};
}

Mat3 rotationFromVector(const Vec3& w) {
  const double th = w.norm();
  if (th < 1e-12) return Mat3::Identity() + skew(w);
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

Vec3 vectorFromRotation(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

double rotationAngle(const Mat3& R) {
  const double c = std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

namespace {
// V(w) = I + (1-cos th)/th^2 W + (th - sin th)/th^3 W^2, the left Jacobian of SO(3).
Mat3 leftJacobian(const Vec3& w) {
  const double th = w.norm();
  const Mat3 W = skew(w);
  if (th < 1e-8) return Mat3::Identity() + 0.5 * W + W * W / 6.0;
  return Mat3::Identity() + (1 - std::cos(th)) / (th * th) * W + (th - std::sin(th)) / (th * th * th) * W * W;
}
} // namespace

Mat4 se3Exp(const Vec6& xi) {
  const Vec3 w = xi.head<3>();
  const Vec3 v = xi.tail<3>();
  return makeRigid(rotationFromVector(w), leftJacobian(w) * v);
}

Vec6 se3Log(const Mat4& T) {
  const Vec3 w = vectorFromRotation(T.topLeftCorner<3, 3>());
  Vec6 xi;
  xi.head<3>() = w;
  xi.tail<3>() = leftJacobian(w).inverse() * T.topRightCorner<3, 1>();
  return xi;
}

} // namespace mtfn
