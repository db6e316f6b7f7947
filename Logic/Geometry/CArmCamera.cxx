#include "Geometry/CArmCamera.h"

#include "Core/Error.h"

#include <cmath>
#include <sstream>

namespace mtfn {

CArmCamera::CArmCamera(int width, int height, double sid, Vec2 pixelSpacing, Vec2 principalPoint)
    : width_(width), height_(height), sid_(sid), spacing_(pixelSpacing), pp_(principalPoint) {
  std::ostringstream err;
  if (width <= 0 || height <= 0) err << "image size " << width << "x" << height << " is not positive";
  else if (!std::isfinite(sid) || sid <= 0) err << "SID " << sid << " mm is not a positive number";
  else if (!pixelSpacing.allFinite() || pixelSpacing.minCoeff() <= 0)
    err << "pixel spacing (" << pixelSpacing.transpose() << ") mm is not positive";
  else if (!principalPoint.allFinite()) err << "principal point is not finite";
  if (!err.str().empty()) throw InputError("C-arm camera: " + err.str());
}

CArmCamera::CArmCamera(int width, int height, double sid, Vec2 pixelSpacing)
    : CArmCamera(width, height, sid, pixelSpacing, Vec2((width - 1) / 2.0, (height - 1) / 2.0)) {}

Mat3 CArmCamera::K() const {
  Mat3 K = Mat3::Identity();
  K(0, 0) = sid_ / spacing_.x();
  K(1, 1) = sid_ / spacing_.y();
  K(0, 2) = pp_.x();
  K(1, 2) = pp_.y();
  return K;
}

Mat34 CArmCamera::projectionMatrix(const Mat4& XToSource) const { return K() * XToSource.topRows<3>(); }

Vec2 CArmCamera::project(const Vec3& p) const {
  return {sid_ / spacing_.x() * p.x() / p.z() + pp_.x(), sid_ / spacing_.y() * p.y() / p.z() + pp_.y()};
}

Vec3 CArmCamera::detectorPoint(double u, double v) const {
  return {(u - pp_.x()) * spacing_.x(), (v - pp_.y()) * spacing_.y(), sid_};
}

Ray CArmCamera::rayThroughPixel(double u, double v) const { return {Vec3::Zero(), detectorPoint(u, v).normalized()}; }

CArmCamera CArmCamera::atLevel(int k) const {
  if (k < 1) throw InputError("C-arm camera: level " + std::to_string(k) + " is not >= 1");
  if (width_ / k < 1 || height_ / k < 1)
    throw InputError("C-arm camera: level " + std::to_string(k) + " leaves no pixel of a " + std::to_string(width_) +
                     "x" + std::to_string(height_) + " image");
  const Vec2 c = (pp_.array() + 0.5) / k - 0.5;
  return CArmCamera(width_ / k, height_ / k, sid_, spacing_ * k, c);
}

} // namespace mtfn
