#include "Pose/ProjectionDlt.h"

#include "Core/Error.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <cmath>
#include <limits>

namespace mtfn {

namespace {

using Mat12 = Eigen::Matrix<double, 12, 12>;
using Vec12 = Eigen::Matrix<double, 12, 1>;

/// 2D normalisation: centroid to 0, mean distance sqrt(2).
Mat3 normalization2D(const std::vector<Vec2>& uv) {
  Vec2 c = Vec2::Zero();
  for (const auto& p : uv) c += p;
  c /= uv.size();
  double d = 0;
  for (const auto& p : uv) d += (p - c).norm();
  d /= uv.size();
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Mat3 T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

/// 3D normalisation: centroid to 0, mean distance sqrt(3).
Mat4 normalization3D(const std::vector<Vec3>& X) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : X) c += p;
  c /= X.size();
  double d = 0;
  for (const auto& p : X) d += (p - c).norm();
  d /= X.size();
  const double s = d > 0 ? std::sqrt(3.0) / d : 1.0;
  Mat4 U = Mat4::Identity() * s;
  U(3, 3) = 1;
  U.topRightCorner<3, 1>() = -s * c;
  return U;
}

/// Scale P so that its left 3x3 has a unit third row and positive determinant; then
/// (P X)_3 is the depth of X along the principal ray.
Mat34 canonicalScale(Mat34 P) {
  const double n = P.block<1, 3>(2, 0).norm();
  if (n > 0) P /= n;
  if (P.leftCols<3>().determinant() < 0) P = -P;
  return P;
}

/// Gold-standard refinement: Levenberg-Marquardt on the 2D reprojection error over the
/// 12 entries of P. The scale gauge is harmless under damping; P is rescaled after.
Mat34 refineProjection(const Mat34& P0, const std::vector<Vec2>& uv, const std::vector<Vec3>& X) {
  Vec12 p;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) p[4 * r + c] = P0(r, c);
  const int n = static_cast<int>(uv.size());
  auto residuals = [&](const Vec12& q, Eigen::VectorXd& e, Eigen::MatrixXd* J) {
    e.resize(2 * n);
    if (J) J->setZero(2 * n, 12);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector4d Xh = X[i].homogeneous();
      const double a = q.segment<4>(0).dot(Xh), b = q.segment<4>(4).dot(Xh), w = q.segment<4>(8).dot(Xh);
      e[2 * i] = a / w - uv[i].x();
      e[2 * i + 1] = b / w - uv[i].y();
      if (J) {
        J->block<1, 4>(2 * i, 0) = Xh.transpose() / w;
        J->block<1, 4>(2 * i, 8) = -a / (w * w) * Xh.transpose();
        J->block<1, 4>(2 * i + 1, 4) = Xh.transpose() / w;
        J->block<1, 4>(2 * i + 1, 8) = -b / (w * w) * Xh.transpose();
      }
    }
  };
  Eigen::VectorXd e, eNew;
  Eigen::MatrixXd J;
  residuals(p, e, &J);
  double cost = e.squaredNorm(), lambda = 1e-3;
  for (int it = 0; it < 50; ++it) {
    const Mat12 H = J.transpose() * J;
    const Vec12 g = J.transpose() * e;
    Mat12 A = H;
    A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
    const Vec12 step = A.ldlt().solve(-g);
    const Vec12 q = p + step;
    residuals(q, eNew, nullptr);
    const double newCost = eNew.squaredNorm();
    if (newCost < cost) {
      const bool converged = cost - newCost < 1e-12 * cost;
      p = q;
      cost = newCost;
      residuals(p, e, &J);
      lambda = std::max(lambda / 10, 1e-12);
      if (converged) break;
    } else {
      lambda *= 10;
      if (lambda > 1e10) break;
    }
  }
  Mat34 P;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) P(r, c) = p[4 * r + c];
  return P;
}

} // namespace

double reprojectionRms(const Mat34& P, const std::vector<Vec2>& uv, const std::vector<Vec3>& X) {
  if (uv.empty()) return 0;
  double s = 0;
  for (size_t i = 0; i < uv.size(); ++i) s += (projectWith(P, X[i]) - uv[i]).squaredNorm();
  return std::sqrt(s / uv.size());
}

DltResult estimateProjectionDlt(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const DltOptions& o) {
  if (uv.size() != X.size()) throw ProcessingError("DLT: 2D and 3D point counts differ");
  const int n = static_cast<int>(uv.size());
  if (n < 6) throw ProcessingError("DLT: needs at least 6 point pairs, got " + std::to_string(n));
  for (int i = 0; i < n; ++i)
    if (!uv[i].allFinite() || !X[i].allFinite())
      throw ProcessingError("DLT: point pair " + std::to_string(i) + " is not finite");
  // Coplanar or collinear 3D points leave P undetermined (a family of solutions): refuse.
  Vec3 c = Vec3::Zero();
  for (const auto& p : X) c += p;
  c /= n;
  Eigen::MatrixXd D(n, 3);
  for (int i = 0; i < n; ++i) D.row(i) = (X[i] - c).transpose();
  const Vec3 sv = Eigen::JacobiSVD<Eigen::MatrixXd>(D).singularValues();
  if (sv[0] <= 0 || sv[2] / sv[0] < 0.02)
    throw ProcessingError("DLT: the 3D points are (nearly) coplanar (thickness/extent " +
                          std::to_string(sv[2] / std::max(sv[0], 1e-300)) +
                          "): use points from both layers, or PnP with known intrinsics");

  const Mat3 T = o.normalize ? normalization2D(uv) : Mat3::Identity();
  const Mat4 U = o.normalize ? normalization3D(X) : Mat4::Identity();
  Eigen::MatrixXd A(2 * n, 12);
  for (int i = 0; i < n; ++i) {
    const Vec3 x = T * uv[i].homogeneous();
    const Eigen::RowVector4d Xt = (U * X[i].homogeneous()).transpose();
    A.row(2 * i) << Eigen::RowVector4d::Zero(), -x.z() * Xt, x.y() * Xt;
    A.row(2 * i + 1) << x.z() * Xt, Eigen::RowVector4d::Zero(), -x.x() * Xt;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto s = svd.singularValues();
  DltResult r;
  r.conditioning = s[11] > 0 ? s[10] / s[11] : std::numeric_limits<double>::infinity();
  if (r.conditioning < o.minConditioning)
    throw ProcessingError("DLT: the point configuration does not determine P (sigma11/sigma12 = " +
                          std::to_string(r.conditioning) + " < " + std::to_string(o.minConditioning) + ")");
  const Vec12 p = svd.matrixV().col(11);
  Mat34 Pn;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 4; ++col) Pn(row, col) = p[4 * row + col];
  r.linearP = canonicalScale(T.inverse() * Pn * U);
  r.linearRmsPx = reprojectionRms(r.linearP, uv, X);
  r.P = o.refine ? canonicalScale(refineProjection(r.linearP, uv, X)) : r.linearP;
  r.rmsPx = reprojectionRms(r.P, uv, X);
  if (r.rmsPx > r.linearRmsPx) { // refinement must never make it worse
    r.P = r.linearP;
    r.rmsPx = r.linearRmsPx;
  }
  return r;
}

CameraDecomposition decomposeProjection(const Mat34& Pin, const Vec3& frontPoint) {
  Mat34 P = Pin;
  // P is defined up to scale; choose the sign that puts the object in front (w > 0).
  if ((P * frontPoint.homogeneous()).z() < 0) P = -P;
  const Mat3 M = P.leftCols<3>();
  // RQ via the flip trick: with J the anti-identity, QR of (J M)^T gives M = (J R^T J)(J Q^T).
  Mat3 J = Mat3::Zero();
  J(0, 2) = J(1, 1) = J(2, 0) = 1;
  Eigen::HouseholderQR<Mat3> qr((J * M).transpose());
  const Mat3 Q = qr.householderQ();
  const Mat3 Rq = qr.matrixQR().triangularView<Eigen::Upper>();
  Mat3 K = J * Rq.transpose() * J;
  Mat3 R = J * Q.transpose();
  // Positive diagonal of K: K D, D R with D = diag(sign K_ii) (D^2 = I, K R unchanged).
  const Mat3 D = Vec3(K(0, 0) < 0 ? -1 : 1, K(1, 1) < 0 ? -1 : 1, K(2, 2) < 0 ? -1 : 1).asDiagonal();
  K = K * D;
  R = D * R;
  const double scale = K(2, 2);
  CameraDecomposition out;
  out.K = K / scale;
  out.R = R;
  // Camera centre: M C + p4 = 0.
  out.centre = -M.inverse() * P.col(3);
  out.t = -R * out.centre;
  out.mirrored = R.determinant() < 0;
  return out;
}

DltSid dltImpliedSid(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const Vec2& pixelSpacingMm) {
  const auto sidOf = [&](const Mat34& P) {
    const Mat3 K = decomposeProjection(P, X.front()).K;
    return 0.5 * (K(0, 0) * pixelSpacingMm.x() + K(1, 1) * pixelSpacingMm.y());
  };
  DltSid r;
  r.sidMm = sidOf(estimateProjectionDlt(uv, X).P);
  const size_t n = uv.size();
  r.sdMm = std::numeric_limits<double>::infinity(); // unknown until every leave-one-out fit works
  if (n < 7) return r;
  DltOptions linear;
  linear.refine = false;
  std::vector<double> loo;
  for (size_t k = 0; k < n; ++k) {
    std::vector<Vec2> u;
    std::vector<Vec3> x;
    for (size_t i = 0; i < n; ++i)
      if (i != k) {
        u.push_back(uv[i]);
        x.push_back(X[i]);
      }
    try {
      loo.push_back(sidOf(estimateProjectionDlt(u, x, linear).P));
    } catch (const ProcessingError&) {
      // Degenerate without this point: the point holds the geometry, and dropping its
      // subset would understate the spread. Unknown, then.
      return r;
    }
  }
  double mean = 0;
  for (double v : loo) mean += v;
  mean /= double(loo.size());
  double ss = 0;
  for (double v : loo) ss += (v - mean) * (v - mean);
  r.sdMm = std::sqrt(double(loo.size() - 1) / double(loo.size()) * ss);
  return r;
}

} // namespace mtfn
