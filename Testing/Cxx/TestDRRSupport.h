#pragma once
// Helpers of the DRR tests (TestDRR*.cxx): analytic shapes with their exact chord lengths,
// partial-volume voxelisation, camera poses, image comparisons.
#include "DRR/AttenuationVolume.h"
#include "Geometry/CArmCamera.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace mtfn::drrtest {

/// T_Patient^Source of a camera whose focal spot is at `source` (Patient mm) and whose
/// principal ray points at `target`; `up` fixes the roll (+y_Source = image rows is the
/// component of -up orthogonal to the principal ray, so `up` points to row 0).
inline Mat4 lookAt(const Vec3& source, const Vec3& target, const Vec3& up) {
  const Vec3 z = (target - source).normalized();
  const Vec3 y = (-(up - up.dot(z) * z)).normalized();
  const Vec3 x = y.cross(z);
  Mat3 R; // columns: Source axes in Patient coordinates
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return invertRigid(makeRigid(R, source));
}

/// Length of the part of segment p1 -> p2 inside the ellipsoid with centre c, rotation
/// `axes` (columns = the ellipsoid's axes in Patient) and semi-axes r (mm).
inline double chordEllipsoid(const Vec3& p1, const Vec3& p2, const Vec3& c, const Mat3& axes, const Vec3& r) {
  const Vec3 a = (axes.transpose() * (p1 - c)).cwiseQuotient(r);
  const Vec3 d = (axes.transpose() * (p2 - p1)).cwiseQuotient(r);
  const double A = d.squaredNorm(), B = 2 * a.dot(d), C = a.squaredNorm() - 1;
  const double disc = B * B - 4 * A * C;
  if (disc <= 0) return 0.0;
  const double s = std::sqrt(disc);
  const double t0 = std::max(0.0, (-B - s) / (2 * A)), t1 = std::min(1.0, (-B + s) / (2 * A));
  return t1 > t0 ? (t1 - t0) * (p2 - p1).norm() : 0.0;
}

inline double chordSphere(const Vec3& p1, const Vec3& p2, const Vec3& c, double r) {
  return chordEllipsoid(p1, p2, c, Mat3::Identity(), Vec3(r, r, r));
}

/// Length of segment p1 -> p2 inside the axis-aligned box [lo, hi] (mm).
inline double chordBox(const Vec3& p1, const Vec3& p2, const Vec3& lo, const Vec3& hi) {
  double t0 = 0, t1 = 1;
  const Vec3 d = p2 - p1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (p1[a] < lo[a] || p1[a] > hi[a]) return 0;
      continue;
    }
    double ta = (lo[a] - p1[a]) / d[a], tb = (hi[a] - p1[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0 ? (t1 - t0) * d.norm() : 0.0;
}

/// A volume whose voxel values are the mean of f over ss^3 sub-samples of the voxel;
/// voxels whose centre and 8 corners agree are taken as uniform (f is piecewise smooth
/// with sharp surfaces, so this only spares the interior work).
inline VolumeF voxelise(std::array<int, 3> n, const Vec3& spacing, const Vec3& origin, const Mat3& direction,
                        const std::function<float(const Vec3&)>& f, int ss = 4) {
  VolumeF v(n, spacing, origin, direction);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3 idx(i, j, k);
        const float c = f(v.physicalPoint(idx));
        bool uniform = true;
        for (int corner = 0; corner < 8 && uniform; ++corner) {
          const Vec3 o((corner & 1) - 0.5, ((corner >> 1) & 1) - 0.5, ((corner >> 2) & 1) - 0.5);
          uniform = f(v.physicalPoint(idx + o)) == c;
        }
        if (uniform) {
          v.at(i, j, k) = c;
          continue;
        }
        double sum = 0;
        for (int c2 = 0; c2 < ss; ++c2)
          for (int b = 0; b < ss; ++b)
            for (int a = 0; a < ss; ++a)
              sum += f(v.physicalPoint(idx + Vec3((a + 0.5) / ss - 0.5, (b + 0.5) / ss - 0.5, (c2 + 0.5) / ss - 0.5)));
        v.at(i, j, k) = static_cast<float>(sum / (ss * ss * ss));
      }
  return v;
}

/// A smooth-ish torso-like mu volume (1/mm): an elliptic body with a slow density
/// gradient, two lungs, a spine cylinder and a contrast vessel; partial-volume edges.
/// Grid centred on the origin, identity direction unless given.
inline VolumeF torsoLikeMu(std::array<int, 3> n, const Vec3& spacing, const Mat3& direction = Mat3::Identity()) {
  const Vec3 half(0.5 * (n[0] - 1) * spacing.x(), 0.5 * (n[1] - 1) * spacing.y(), 0.5 * (n[2] - 1) * spacing.z());
  const Vec3 ext = half.cwiseProduct(Vec3(2, 2, 2));
  const double ax = 0.42 * ext.x(), ay = 0.36 * ext.y();
  auto f = [=](const Vec3& p) -> float {
    const double ex = p.x() / ax, ey = p.y() / ay;
    if (ex * ex + ey * ey > 1.0 || std::abs(p.z()) > 0.45 * ext.z()) return 0.0f;
    double mu = 0.019 * (1.0 + 0.05 * std::sin(p.z() / 23.0) + 0.04 * ex);
    const double lx = (std::abs(p.x()) - 0.45 * ax) / (0.3 * ax), ly = (p.y() + 0.1 * ay) / (0.55 * ay);
    if (lx * lx + ly * ly < 1.0) mu = 0.004; // lungs
    const double sx = p.x() / (0.14 * ax), sy = (p.y() - 0.55 * ay) / (0.14 * ay);
    if (sx * sx + sy * sy < 1.0) mu = 0.035; // spine
    const double vx = (p.x() - 0.12 * ax) / (0.06 * ax), vy = (p.y() - 0.25 * ay) / (0.06 * ay);
    if (vx * vx + vy * vy < 1.0) mu = 0.028; // contrast vessel
    return static_cast<float>(mu);
  };
  // Origin so that the grid is centred on (0, 0, 0) whatever the direction.
  const Vec3 origin = -(direction * half);
  VolumeF v = voxelise(
      n, spacing, origin, direction,
      [&](const Vec3& p) {
        // Evaluate the shape in the grid's own axes so a rotated grid holds a rotated torso.
        return f(direction.transpose() * p);
      },
      3);
  return v;
}

/// Root mean square of a CV_32F image.
inline double rms(const cv::Mat& a) {
  const double n = static_cast<double>(a.total());
  return std::sqrt(a.dot(a) / n);
}

/// RMS of (a - b) divided by the RMS of b.
inline double relativeRms(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d = a - b;
  return rms(d) / rms(b);
}

inline double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  double mx = 0;
  cv::minMaxLoc(cv::abs(a - b), nullptr, &mx);
  return mx;
}

inline double maxValue(const cv::Mat& a) {
  double mx = 0;
  cv::minMaxLoc(a, nullptr, &mx);
  return mx;
}

/// Area average of k x k blocks after cropping to k * floor(W / k) x k * floor(H / k)
/// (the level rule of Docs/Conventions.md "Levels").
inline cv::Mat blockAverage(const cv::Mat& img, int k) {
  const int W = img.cols / k, H = img.rows / k;
  cv::Mat out(H, W, CV_32F, cv::Scalar(0));
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      double s = 0;
      for (int b = 0; b < k; ++b)
        for (int a = 0; a < k; ++a) s += img.at<float>(v * k + b, u * k + a);
      out.at<float>(v, u) = static_cast<float>(s / (k * k));
    }
  return out;
}

} // namespace mtfn::drrtest
