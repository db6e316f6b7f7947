#include "Calibration/PivotCalibration.h"

#include "Core/Error.h"
#include "Core/Format.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mtfn {

namespace {

constexpr double kDeg = 180.0 / M_PI;

struct PivotSolution {
  Vec3 r, p;
};

/// Stacked [R_k -I][r; p] = -t_k over the kept poses, solved by SVD (minimum-norm least
/// squares). The conditioning was checked before, so the SVD only guards rounding.
PivotSolution solve(const std::vector<Mat4>& poses, const std::vector<int>& keep) {
  const Eigen::Index rows = 3 * static_cast<Eigen::Index>(keep.size());
  Eigen::MatrixXd A(rows, 6);
  Eigen::VectorXd b(rows);
  for (size_t n = 0; n < keep.size(); ++n) {
    const Mat4& T = poses[keep[n]];
    A.block<3, 3>(3 * n, 0) = T.topLeftCorner<3, 3>();
    A.block<3, 3>(3 * n, 3) = -Mat3::Identity();
    b.segment<3>(3 * n) = -T.topRightCorner<3, 1>();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd x = svd.solve(b);
  return {x.head<3>(), x.tail<3>()};
}

/// sqrt(lambda_min(I - M^T M)), M the mean rotation matrix of the kept poses (rad). The
/// Schur complement of the normal equations after eliminating p is N (I - M^T M), so this
/// sets the precision of r in its worst direction.
double weakestAxisSpread(const std::vector<Mat4>& poses, const std::vector<int>& keep) {
  Mat3 M = Mat3::Zero();
  for (int k : keep) M += poses[k].topLeftCorner<3, 3>();
  M /= static_cast<double>(keep.size());
  const Mat3 S = Mat3::Identity() - M.transpose() * M;
  Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (S + S.transpose()));
  return std::sqrt(std::max(0.0, eig.eigenvalues()[0]));
}

/// Numbers in messages, 2 decimals unless asked otherwise.
std::string fmt(double x, int decimals = 2) { return formatFixed(x, decimals); }

} // namespace

double maxPairwiseRotationAngle(const std::vector<Mat4>& poses) {
  // O(N^2) over at most 4000 evenly spaced poses: a pivoting recording at 15-60 Hz has far
  // more samples than needed to find its extreme orientations.
  const size_t stride = std::max<size_t>(1, (poses.size() + 3999) / 4000);
  std::vector<Mat3> R;
  for (size_t k = 0; k < poses.size(); k += stride) R.push_back(poses[k].topLeftCorner<3, 3>());
  double minCos = 1;
  for (size_t i = 0; i < R.size(); ++i)
    for (size_t j = i + 1; j < R.size(); ++j) minCos = std::min(minCos, 0.5 * (R[i].cwiseProduct(R[j]).sum() - 1));
  return std::acos(std::clamp(minCos, -1.0, 1.0));
}

Mat4 tipFrameFromOffset(const Vec3& r) {
  const double len = r.norm();
  if (len < 1e-9) return Mat4::Identity();
  const Vec3 z = r / len;
  // Plus/SlicerIGT: x from the tool's x axis unless that is within 20 deg of the shaft.
  const Vec3 ref = std::abs(z.x()) < std::cos(20.0 / kDeg) ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 y = z.cross(ref).normalized();
  const Vec3 x = y.cross(z).normalized();
  Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return makeRigid(R, r);
}

PivotCalibrationResult calibratePivot(const std::vector<Mat4>& poses, const PivotCalibrationOptions& o) {
  const int n = static_cast<int>(poses.size());
  if (n < std::max(o.minPoses, 2))
    throw InputError("pivot calibration needs at least " + std::to_string(std::max(o.minPoses, 2)) +
                     " valid tool poses (got " + std::to_string(n) + ")");
  for (int k = 0; k < n; ++k) {
    // 1e-3: trackers report rotations in single precision.
    const std::string problem = rigidTransformProblem(poses[k], 1e-3);
    if (!problem.empty())
      throw InputError("pivot calibration: pose " + std::to_string(k) + " is not rigid: " + problem);
  }

  PivotCalibrationResult res;
  res.rotationSpreadDeg = maxPairwiseRotationAngle(poses) * kDeg;
  std::vector<int> keep(n);
  for (int k = 0; k < n; ++k) keep[k] = k;
  res.weakestAxisSpreadDeg = weakestAxisSpread(poses, keep) * kDeg;
  if (res.rotationSpreadDeg < o.minRotationSpreadDeg)
    throw ProcessingError("pivot calibration: the tool was not pivoted enough: its orientations span " +
                          fmt(res.rotationSpreadDeg) + " deg, at least " + fmt(o.minRotationSpreadDeg) +
                          " deg are needed (tilt the tool around its tip in all directions)");
  if (res.weakestAxisSpreadDeg < o.minWeakestAxisSpreadDeg)
    throw ProcessingError("pivot calibration: the tool was rotated about one axis only (rotation spread " +
                          fmt(res.rotationSpreadDeg) + " deg, but only " + fmt(res.weakestAxisSpreadDeg) +
                          " deg RMS about the weakest axis, at least " + fmt(o.minWeakestAxisSpreadDeg) +
                          " deg needed): the tip cannot be located along that axis; pivot in a cone, "
                          "not in a plane or by spinning the shaft");

  PivotSolution s;
  std::vector<double> e(n);
  for (int it = 0;; ++it) {
    s = solve(poses, keep);
    for (int k = 0; k < n; ++k)
      e[k] = (poses[k].topLeftCorner<3, 3>() * s.r + poses[k].topRightCorner<3, 1>() - s.p).norm();
    if (!o.removeOutliers || it >= o.maxOutlierIterations) break;
    double mean = 0, var = 0, sum2 = 0;
    for (int k : keep) {
      mean += e[k];
      sum2 += e[k] * e[k];
    }
    mean /= keep.size();
    for (int k : keep) var += (e[k] - mean) * (e[k] - mean);
    const double sd = std::sqrt(var / keep.size()), rms = std::sqrt(sum2 / keep.size());
    const double limit = std::max({mean + 3 * sd, 3 * rms, o.outlierFloorMm});
    std::vector<int> next;
    for (int k = 0; k < n; ++k)
      if (e[k] <= limit) next.push_back(k);
    if (next == keep) break;
    if (n - static_cast<int>(next.size()) > o.maxOutlierFraction * n || static_cast<int>(next.size()) < o.minPoses)
      throw ProcessingError("pivot calibration: " + std::to_string(n - next.size()) + " of " + std::to_string(n) +
                            " poses are more than " + fmt(limit) +
                            " mm from a common pivot point: the tip was not held still in the divot");
    keep = std::move(next);
    const double weak = weakestAxisSpread(poses, keep) * kDeg;
    if (weak < o.minWeakestAxisSpreadDeg)
      throw ProcessingError(
          "pivot calibration: after rejecting outlier poses the rotation about the weakest "
          "axis is only " +
          fmt(weak) + " deg RMS (at least " + fmt(o.minWeakestAxisSpreadDeg) + " deg needed)");
  }

  res.tipInTool = s.r;
  res.pivotInTracker = s.p;
  res.tipToTool = tipFrameFromOffset(s.r);
  res.residualsMm = e;
  res.posesUsed = static_cast<int>(keep.size());
  std::vector<bool> kept(n, false);
  for (int k : keep) kept[k] = true;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < n; ++k) {
    if (!kept[k]) {
      res.outliers.push_back(k);
      continue;
    }
    sum += e[k];
    sum2 += e[k] * e[k];
    res.maxErrorMm = std::max(res.maxErrorMm, e[k]);
  }
  res.meanErrorMm = sum / keep.size();
  res.rmsErrorMm = std::sqrt(sum2 / keep.size());
  if (res.rmsErrorMm > o.maxRmsErrorMm)
    throw ProcessingError("pivot calibration: the RMS error is " + fmt(res.rmsErrorMm) + " mm over " +
                          std::to_string(res.posesUsed) + " poses (at most " + fmt(o.maxRmsErrorMm) +
                          " mm accepted): the tip moved in the divot during the recording, or the tool bends");
  return res;
}

} // namespace mtfn
