#include "Calibration/PointRegistration.h"

#include "Core/Error.h"

#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <sstream>

namespace mtfn {

namespace {

struct ClosedForm {
  Mat4 T = Mat4::Identity();
  double scale = 1;
  Vec3 sigma{0, 0, 0}; // singular values of H / sum(w)
  bool ok = false;
};

/// Arun/Umeyama with the reflection fix D = diag(1, 1, sign det(V U^T)). H is formed from
/// centred coordinates: raw coordinates would mix the translation into the rotation.
ClosedForm closedForm(const std::vector<Vec3>& p, const std::vector<Vec3>& q, const std::vector<double>& w,
                      double minSingularRatio) {
  ClosedForm r;
  double W = 0;
  Vec3 pm = Vec3::Zero(), qm = Vec3::Zero();
  for (size_t i = 0; i < p.size(); ++i) {
    W += w[i];
    pm += w[i] * p[i];
    qm += w[i] * q[i];
  }
  if (!(W > 0)) return r;
  pm /= W;
  qm /= W;
  Mat3 H = Mat3::Zero();
  double varP = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec3 a = p[i] - pm, b = q[i] - qm;
    H += w[i] * a * b.transpose();
    varP += w[i] * a.squaredNorm();
  }
  H /= W;
  varP /= W;
  // Dynamic-size SVD: the fixed-size 3x3 one trips a false -Wmaybe-uninitialized in GCC 12.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(H), Eigen::ComputeFullU | Eigen::ComputeFullV);
  r.sigma = svd.singularValues();
  if (!(r.sigma[0] > 0) || !(r.sigma[1] >= minSingularRatio * r.sigma[0]) || !(varP > 0)) return r;
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Mat3 R = V * D * U.transpose();
  r.scale = (r.sigma.asDiagonal() * D).trace() / varP;
  r.T = makeRigid(R, qm - R * pm);
  r.ok = true;
  return r;
}

} // namespace

bool fitRigid(const std::vector<Vec3>& moving, const std::vector<Vec3>& fixed, const std::vector<double>& weights,
              Mat4& movingToFixed, double minSingularRatio) {
  if (moving.size() != fixed.size() || moving.size() < 3) return false;
  const std::vector<double> ones(moving.size(), 1.0);
  const ClosedForm c = closedForm(moving, fixed, weights.empty() ? ones : weights, minSingularRatio);
  if (c.ok) movingToFixed = c.T;
  return c.ok;
}

PointRegistrationResult registerPoints(const std::vector<Vec3>& moving, const std::vector<Vec3>& fixed,
                                       const std::vector<double>& weightsIn, const PointRegistrationOptions& options) {
  const size_t n = moving.size();
  if (fixed.size() != n) {
    std::ostringstream s;
    s << "point registration: " << n << " moving points but " << fixed.size() << " fixed points (they are paired)";
    throw InputError(s.str());
  }
  if (!weightsIn.empty() && weightsIn.size() != n) {
    std::ostringstream s;
    s << "point registration: " << weightsIn.size() << " weights for " << n << " point pairs";
    throw InputError(s.str());
  }
  std::vector<double> w = weightsIn.empty() ? std::vector<double>(n, 1.0) : weightsIn;
  int used = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!moving[i].allFinite() || !fixed[i].allFinite())
      throw InputError("point registration: point " + std::to_string(i + 1) + " has a non-finite coordinate");
    if (!std::isfinite(w[i]) || w[i] < 0)
      throw InputError("point registration: weight of point " + std::to_string(i + 1) + " is negative or not finite");
    if (w[i] > 0) ++used;
  }
  if (used < 3)
    throw InputError("point registration needs at least 3 point pairs with positive weight (got " +
                     std::to_string(used) + ")");

  const ClosedForm c = closedForm(moving, fixed, w, options.minSingularRatio);
  if (!c.ok) {
    std::ostringstream s;
    s << "point registration: the points are collinear or coincide, so the rotation is undetermined "
         "(singular values of the cross-covariance "
      << c.sigma.transpose() << " mm^2, sigma2/sigma1 = " << (c.sigma[0] > 0 ? c.sigma[1] / c.sigma[0] : 0.0) << " < "
      << options.minSingularRatio << ")";
    throw ProcessingError(s.str());
  }

  PointRegistrationResult r;
  r.movingToFixed = c.T;
  r.scale = c.scale;
  r.scaleSuspicious = std::abs(c.scale - 1) > options.scaleTolerance;
  r.singularValues = c.sigma;
  r.pointsUsed = used;
  r.residualsMm.resize(n);
  double sum2 = 0;
  for (size_t i = 0; i < n; ++i) {
    r.residualsMm[i] = (transformPoint(c.T, moving[i]) - fixed[i]).norm();
    if (w[i] > 0) sum2 += r.residualsMm[i] * r.residualsMm[i];
  }
  r.freMm = std::sqrt(sum2 / used);

  if (options.leaveOneOut) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r.treLeaveOneOutMm.assign(n, nan);
    double loo2 = 0;
    int finite = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!(w[i] > 0) || used - 1 < 3) continue;
      std::vector<double> wi = w;
      wi[i] = 0;
      const ClosedForm ci = closedForm(moving, fixed, wi, options.minSingularRatio);
      if (!ci.ok) continue;
      r.treLeaveOneOutMm[i] = (transformPoint(ci.T, moving[i]) - fixed[i]).norm();
      loo2 += r.treLeaveOneOutMm[i] * r.treLeaveOneOutMm[i];
      ++finite;
    }
    r.treLeaveOneOutRmsMm = finite ? std::sqrt(loo2 / finite) : nan;
  }
  return r;
}

} // namespace mtfn
