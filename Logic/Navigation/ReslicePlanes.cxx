#include "Navigation/ReslicePlanes.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace mtfn {

std::array<ReslicePlane, 4> reslicePlanesThroughTip(const Vec3& tip, const Vec3& direction) {
  const Vec3 L = Vec3::UnitX(), P = Vec3::UnitY(), S = Vec3::UnitZ();
  std::array<ReslicePlane, 4> planes{
      {{"axial", tip, L, P}, {"sagittal", tip, P, -S}, {"coronal", tip, L, -S}, {"needle", tip, L, P}}};
  const Vec3 d = direction.normalized();
  Vec3 u = d.cross(S);
  if (u.norm() < 1e-6) u = L; // needle along the patient axis: any plane containing it; take x
  planes[3].vAxis = d;
  planes[3].uAxis = (u - u.dot(d) * d).normalized();
  return planes;
}

PlanePoint toPlanePixel(const ReslicePlane& plane, const Vec3& p, int width, int height, double s) {
  const Vec3 d = p - plane.origin;
  return {Vec2(d.dot(plane.uAxis) / s + (width - 1) / 2.0, d.dot(plane.vAxis) / s + (height - 1) / 2.0),
          d.dot(plane.normal())};
}

cv::Mat reslice(const VolumeF& ct, const ReslicePlane& plane, int width, int height, double s, float outside) {
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    throw InputError("reslice: image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " outside 1..8192");
  if (!(s > 0) || !std::isfinite(s)) throw InputError("reslice: pixel spacing must be positive and finite");
  if (ct.voxels.size() != ct.voxelCount() || ct.voxelCount() == 0) throw InputError("reslice: the CT has no voxels");
  cv::Mat out(height, width, CV_32F);
  // Continuous voxel index of pixel (c, r) is affine in (c, r): step along the row.
  const Vec3 i0 =
      ct.continuousIndex(plane.origin - ((width - 1) / 2.0) * s * plane.uAxis - ((height - 1) / 2.0) * s * plane.vAxis);
  const Vec3 di = ct.continuousIndex(plane.origin + s * plane.uAxis) - ct.continuousIndex(plane.origin);
  const Vec3 dj = ct.continuousIndex(plane.origin + s * plane.vAxis) - ct.continuousIndex(plane.origin);
  const int nx = ct.size[0], ny = ct.size[1], nz = ct.size[2];
  for (int r = 0; r < height; ++r) {
    float* row = out.ptr<float>(r);
    for (int c = 0; c < width; ++c) {
      const Vec3 q = i0 + c * di + r * dj;
      // Inside the grid of voxel centres (a single-voxel axis accepts only its centre).
      if (q.x() < 0 || q.y() < 0 || q.z() < 0 || q.x() > nx - 1 || q.y() > ny - 1 || q.z() > nz - 1) {
        row[c] = outside;
        continue;
      }
      const int x0 = std::min(int(q.x()), std::max(0, nx - 2)), y0 = std::min(int(q.y()), std::max(0, ny - 2)),
                z0 = std::min(int(q.z()), std::max(0, nz - 2));
      const int x1 = std::min(x0 + 1, nx - 1), y1 = std::min(y0 + 1, ny - 1), z1 = std::min(z0 + 1, nz - 1);
      const double fx = q.x() - x0, fy = q.y() - y0, fz = q.z() - z0;
      auto at = [&](int i, int j, int k) { return double(ct.at(i, j, k)); };
      const double c00 = at(x0, y0, z0) * (1 - fx) + at(x1, y0, z0) * fx,
                   c10 = at(x0, y1, z0) * (1 - fx) + at(x1, y1, z0) * fx;
      const double c01 = at(x0, y0, z1) * (1 - fx) + at(x1, y0, z1) * fx,
                   c11 = at(x0, y1, z1) * (1 - fx) + at(x1, y1, z1) * fx;
      row[c] = float((c00 * (1 - fy) + c10 * fy) * (1 - fz) + (c01 * (1 - fy) + c11 * fy) * fz);
    }
  }
  return out;
}

cv::Mat drawReslice(const cv::Mat& slice, const ReslicePlane& plane, double s, const Vec3& tip, const Vec3& shaft,
                    const std::optional<Vec3>& target, double centre, double width) {
  cv::Mat grey, out;
  slice.convertTo(grey, CV_8U, 255.0 / width, 255.0 * (0.5 - centre / width));
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  auto pt = [&](const Vec3& p) {
    const Vec2 q = toPlanePixel(plane, p, slice.cols, slice.rows, s).px;
    return cv::Point(int(std::lround(q.x())), int(std::lround(q.y())));
  };
  cv::line(out, pt(shaft), pt(tip), cv::Scalar(0, 200, 255), 2, cv::LINE_AA);
  cv::circle(out, pt(tip), 4, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
  if (target) cv::drawMarker(out, pt(*target), cv::Scalar(0, 255, 0), cv::MARKER_CROSS, 10, 1);
  return out;
}

} // namespace mtfn
