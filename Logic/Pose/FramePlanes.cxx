#include "Pose/FramePlanes.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace mtfn {

namespace {

/// Least-squares plane through points: unit normal (toward +z) and the centroid.
void fitPlane(const std::vector<Vec3>& X, Vec3& normal, Vec3& centroid) {
  centroid = Vec3::Zero();
  for (const Vec3& x : X) centroid += x;
  centroid /= double(X.size());
  Eigen::MatrixXd A(X.size(), 3);
  for (size_t n = 0; n < X.size(); ++n) A.row(n) = (X[n] - centroid).transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  normal = svd.matrixV().col(2);
  if (normal.z() < 0) normal = -normal;
}

} // namespace

std::vector<FiducialPlane> fiducialPlanes(const FrameDefinition& frame, double tol, int minMembers, double maxTiltDeg) {
  const auto& F = frame.fiducials;
  const double cosTilt = std::cos(maxTiltDeg * M_PI / 180);
  std::vector<char> taken(F.size(), 0);
  std::vector<FiducialPlane> planes;
  for (;;) {
    // The plane through three free centres that holds the most free centres (ties: the
    // smallest sum of distances), a brute force over O(n^3) triples: n is a few tens.
    std::vector<int> best;
    double bestSpread = 1e300;
    for (size_t i = 0; i < F.size(); ++i)
      for (size_t j = i + 1; j < F.size(); ++j)
        for (size_t k = j + 1; k < F.size(); ++k) {
          if (taken[i] || taken[j] || taken[k]) continue;
          const Vec3 a = F[j].center - F[i].center, b = F[k].center - F[i].center;
          Vec3 n = a.cross(b);
          if (n.norm() < 1e-3 * a.norm() * b.norm()) continue; // collinear
          n.normalize();
          if (std::abs(n.z()) < cosTilt) continue;
          std::vector<int> members;
          double spread = 0;
          for (size_t m = 0; m < F.size(); ++m) {
            if (taken[m]) continue;
            const double d = std::abs(n.dot(F[m].center - F[i].center));
            if (d <= tol) {
              members.push_back(int(m));
              spread += d;
            }
          }
          if (members.size() > best.size() || (members.size() == best.size() && spread < bestSpread)) {
            best = members;
            bestSpread = spread;
          }
        }
    if (int(best.size()) < minMembers) break;
    std::vector<Vec3> X;
    for (int m : best) X.push_back(F[m].center);
    FiducialPlane p;
    Vec3 centroid;
    fitPlane(X, p.normal, centroid);
    // Snap a plane normal to z (the usual layered frame) to exactly z, so that its in-plane
    // coordinates are the FG (x, y) to the last bit.
    if (p.normal.cross(Vec3::UnitZ()).norm() < 1e-9) {
      p.normal = Vec3::UnitZ();
    } else {
      p.e1 = (Vec3::UnitX() - Vec3::UnitX().dot(p.normal) * p.normal).normalized();
      p.e2 = p.normal.cross(p.e1);
    }
    p.members = best;
    for (int m : best) {
      taken[m] = 1;
      p.thicknessMm = std::max(p.thicknessMm, std::abs(p.normal.dot(F[m].center - centroid)));
    }
    planes.push_back(p);
  }
  return planes;
}

double flatness(const std::vector<Vec3>& X) {
  if (X.size() < 3) return 0;
  Vec3 c = Vec3::Zero();
  for (const Vec3& x : X) c += x;
  c /= double(X.size());
  Eigen::MatrixXd A(X.size(), 3);
  for (size_t n = 0; n < X.size(); ++n) A.row(n) = (X[n] - c).transpose();
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
  return s(0) > 0 ? s(2) / s(0) : 0;
}

} // namespace mtfn
