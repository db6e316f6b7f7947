#pragma once
// Pinhole model of a C-arm in the Source frame (Docs/Conventions.md): origin at the focal spot,
// +z along the principal ray toward the detector, detector plane z = SID, +x along image
// columns u, +y along image rows v, pixel centres at integer (u, v).
#include "Geometry/RigidTransform.h"

namespace mtfn {

/// A ray in some frame: origin (mm) and unit direction.
struct Ray {
  Vec3 origin;
  Vec3 direction;
};

class CArmCamera {
public:
  CArmCamera() = default;
  /// width/height in px, sid in mm, pixel spacing (mm per px at the detector plane),
  /// principal point in px. Throws InputError on non-positive or non-finite values.
  CArmCamera(int width, int height, double sid, Vec2 pixelSpacing, Vec2 principalPoint);
  /// Same, principal point at the image centre ((W-1)/2, (H-1)/2).
  CArmCamera(int width, int height, double sid, Vec2 pixelSpacing);

  int width() const { return width_; }
  int height() const { return height_; }
  double sid() const { return sid_; }                   ///< mm
  const Vec2& pixelSpacing() const { return spacing_; } ///< mm per px at the detector
  const Vec2& principalPoint() const { return pp_; }    ///< px
  Vec2 focalLengthPx() const { return {sid_ / spacing_.x(), sid_ / spacing_.y()}; }

  /// K = [[SID/s_u, 0, c_u], [0, SID/s_v, c_v], [0, 0, 1]] (px).
  Mat3 K() const;
  /// P = K [I|0] T_X^Source: 3x4 projection of points of frame X into pixels.
  Mat34 projectionMatrix(const Mat4& XToSource) const;

  /// Pixel (u, v) of a point given in the Source frame (mm). z must be > 0.
  Vec2 project(const Vec3& pSource) const;
  /// Pixel of a point of frame X.
  Vec2 project(const Mat4& XToSource, const Vec3& pX) const { return project(transformPoint(XToSource, pX)); }

  /// Point of pixel (u, v) on the detector plane z = SID, Source frame (mm).
  Vec3 detectorPoint(double u, double v) const;
  /// Ray from the focal spot through pixel (u, v), Source frame.
  Ray rayThroughPixel(double u, double v) const;

  /// The camera of down-sampling level k (Docs/Conventions.md "Levels"): crop to k*floor(W/k) x k*floor(H/k),
  /// image size floor(W/k) x floor(H/k), spacing k*s, c' = (c + 0.5)/k - 0.5.
  CArmCamera atLevel(int k) const;

private:
  int width_ = 0, height_ = 0;
  double sid_ = 0.0;
  Vec2 spacing_{1.0, 1.0};
  Vec2 pp_{0.0, 0.0};
};

/// Pixel (u, v) of a point of frame X (mm) under a 3x4 projection matrix P of frame X into
/// pixels: projectionMatrix's, or one estimated without a camera model (the DLT's).
inline Vec2 projectWith(const Mat34& P, const Vec3& X) {
  const Vec3 h = P * X.homogeneous();
  return h.hnormalized();
}

} // namespace mtfn
