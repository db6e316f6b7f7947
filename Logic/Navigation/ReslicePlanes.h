#pragma once
// The four slices a clinician follows the needle on: axial, sagittal, coronal and one along
// the needle, each through the tool's tip, as an origin and two in-plane axes in Patient
// space (LPS mm, Docs/Conventions.md "Patient (CT) space"); the CT resampled on them and the
// needle drawn on the result.
#include "Geometry/RigidTransform.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <array>
#include <optional>
#include <string>

namespace mtfn {

/// A plane through `origin`: image column c, row r (pixel centres) lies at
/// origin + (c - (W-1)/2) s uAxis + (r - (H-1)/2) s vAxis. uAxis and vAxis unit and orthogonal.
struct ReslicePlane {
  std::string name; ///< "axial", "sagittal", "coronal", "needle"
  Vec3 origin{0, 0, 0};
  Vec3 uAxis{1, 0, 0}, vAxis{0, 1, 0};
  Vec3 normal() const { return uAxis.cross(vAxis); }
};

/// Display orientation (radiological, as the CT viewers show them): axial u = +L, v = +P
/// (anterior up); coronal u = +L, v = feet; sagittal u = +P, v = feet; needle: v along the
/// needle's direction (shaft to tip, pointing down the image), u perpendicular to it and to
/// the patient's z axis (to x when the needle runs along z). `needleDirection` unit, Patient.
std::array<ReslicePlane, 4> reslicePlanesThroughTip(const Vec3& tipPatient, const Vec3& needleDirection);

/// A plane's pixel (u, v) of a Patient point projected orthogonally onto it, and its signed
/// distance from the plane (mm, along normal()).
struct PlanePoint {
  Vec2 px{0, 0};
  double distanceMm = 0;
};
PlanePoint toPlanePixel(const ReslicePlane& plane, const Vec3& pPatient, int width, int height, double spacingMm);

/// The CT (HU) trilinearly interpolated at the plane's width x height pixels of spacingMm;
/// outside the CT: `outside` (default air). CV_32F. InputError for a bad size or spacing.
cv::Mat reslice(const VolumeF& ct, const ReslicePlane& plane, int width, int height, double spacingMm,
                float outside = -1000.f);

/// The slice windowed (HU centre, width) to grey with the needle drawn from its shaft point to
/// its tip (their orthogonal projections onto the plane), a ring at the tip and a cross at the
/// target when given. BGR, 8 bits.
cv::Mat drawReslice(const cv::Mat& sliceHU, const ReslicePlane& plane, double spacingMm, const Vec3& tipPatient,
                    const Vec3& shaftPatient, const std::optional<Vec3>& targetPatient = std::nullopt,
                    double windowCentreHU = 40, double windowWidthHU = 400);

} // namespace mtfn
