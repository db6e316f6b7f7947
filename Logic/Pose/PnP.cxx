#include "Pose/PnP.h"

#include "Core/Error.h"

#include <opencv2/calib3d.hpp>

#include <Eigen/SVD>

#include <cmath>

namespace mtfn {

namespace {

struct CvProblem {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  cv::Mat K;
};

CvProblem toCv(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& cam) {
  if (uv.size() != X.size()) throw ProcessingError("PnP: 2D and 3D point counts differ");
  if (uv.size() < 4) throw ProcessingError("PnP: needs at least 4 point pairs, got " + std::to_string(uv.size()));
  CvProblem p;
  for (size_t i = 0; i < uv.size(); ++i) {
    if (!uv[i].allFinite() || !X[i].allFinite())
      throw ProcessingError("PnP: point pair " + std::to_string(i) + " is not finite");
    p.object.emplace_back(X[i].x(), X[i].y(), X[i].z());
    p.image.emplace_back(uv[i].x(), uv[i].y());
  }
  const Mat3 K = cam.K();
  p.K = (cv::Mat_<double>(3, 3) << K(0, 0), 0, K(0, 2), 0, K(1, 1), K(1, 2), 0, 0, 1);
  return p;
}

Mat4 toPose(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Mat3 Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  return makeRigid(Re, Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

PnPResult finish(const Mat4& T, const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& cam) {
  PnPResult r;
  r.XToSource = T;
  double s = 0;
  for (size_t i = 0; i < uv.size(); ++i) {
    const Vec3 p = transformPoint(T, X[i]);
    if (p.z() <= 0) throw ProcessingError("PnP: solution puts a point behind the source");
    s += (cam.project(p) - uv[i]).squaredNorm();
  }
  r.rmsPx = std::sqrt(s / uv.size());
  return r;
}

} // namespace

PnPResult solvePnP(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& cam) {
  CvProblem p = toCv(uv, X, cam);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(p.object, p.image, p.K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP))
    throw ProcessingError("PnP: OpenCV's SQPnP found no solution");
  cv::solvePnPRefineLM(p.object, p.image, p.K, cv::noArray(), rvec, tvec);
  return finish(toPose(rvec, tvec), uv, X, cam);
}

std::vector<PnPResult> solvePlanarPnP(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& cam) {
  // OpenCV's IPPE returns NaN unless the plane is z = 0 about the origin: express the
  // points in a frame of their own plane (centroid, SVD normal) and compose back.
  Vec3 c = Vec3::Zero();
  for (const auto& x : X) c += x;
  c /= static_cast<double>(X.size());
  Eigen::MatrixXd D(X.size(), 3);
  for (size_t n = 0; n < X.size(); ++n) D.row(n) = (X[n] - c).transpose();
  Mat3 B = Eigen::JacobiSVD<Eigen::MatrixXd>(D, Eigen::ComputeFullV).matrixV();
  if (B.determinant() < 0) B.col(2) = -B.col(2);
  const Mat4 planeToX = makeRigid(B, c);
  std::vector<Vec3> local;
  for (const auto& x : X) local.push_back(transformPoint(invertRigid(planeToX), x));
  CvProblem p = toCv(uv, local, cam);
  for (auto& o : p.object) o.z = 0; // coplanar by construction, up to rounding
  std::vector<cv::Mat> rvecs, tvecs;
  cv::solvePnPGeneric(p.object, p.image, p.K, cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
  std::vector<PnPResult> out;
  for (size_t n = 0; n < rvecs.size(); ++n) {
    cv::solvePnPRefineLM(p.object, p.image, p.K, cv::noArray(), rvecs[n], tvecs[n]);
    const Mat4 T = toPose(rvecs[n], tvecs[n]) * invertRigid(planeToX);
    if (!T.allFinite()) continue;
    try {
      out.push_back(finish(T, uv, X, cam));
    } catch (const ProcessingError&) {
      // a branch behind the source is no solution
    }
  }
  if (out.empty()) throw ProcessingError("PnP: no planar pose puts the points in front of the source");
  return out;
}

PnPResult refinePnP(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& cam, const Mat4& guess) {
  CvProblem p = toCv(uv, X, cam);
  cv::Mat R(3, 3, CV_64F), rvec, tvec(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = guess(r, c);
    tvec.at<double>(r) = guess(r, 3);
  }
  cv::Rodrigues(R, rvec);
  cv::solvePnPRefineLM(p.object, p.image, p.K, cv::noArray(), rvec, tvec);
  return finish(toPose(rvec, tvec), uv, X, cam);
}

} // namespace mtfn
