#pragma once
// Ray geometry shared by the DRR tracers: the rays of a C-arm camera expressed in the
// continuous voxel-index space of an attenuation volume, and the checks every DRR input
// must pass.
//
// Frames (Docs/Conventions.md): Patient = CT physical space (LPS, mm); Source = C-arm camera frame
// (focal spot at the origin, detector plane z = SID). The pose is T_Patient^Source
// (x_Source = T x_Patient). Each ray is the segment from the focal spot to the centre of
// its detector pixel: attenuation behind the detector does not reach it.
#include "DRR/AttenuationVolume.h"
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

namespace mtfn {

/// Throws InputError when a DRR cannot be computed: empty volume, detector without pixels
/// (a default-constructed camera), pose not rigid, focal spot inside the volume (the
/// voxel-boundary box), or a mask that is neither empty nor a CV_8U image of the
/// detector's size. `who` prefixes the message ("ray caster", "Siddon tracer").
void checkDrrInputs(const char* who, const AttenuationVolume& volume, const CArmCamera& camera,
                    const Mat4& patientToSource, const cv::Mat& mask);

/// Rays of one image in the volume's continuous index space (unpadded indices, voxel
/// centres at integers). Pixel (u, v)'s ray is p(t) = source + t * direction(u, v),
/// t in [0, 1], t = 1 on the detector; its length in mm is segmentLength(u, v).
struct DrrRays {
  Vec3 source;        ///< focal spot, continuous index
  Mat3 pixelToIndex;  ///< direction(u, v) = pixelToIndex * (u, v, 1)
  Mat3 pixelToSource; ///< Source-frame vector focal spot -> pixel = pixelToSource * (u, v, 1), mm

  Vec3 direction(double u, double v) const { return pixelToIndex * Vec3(u, v, 1.0); }
  double segmentLength(double u, double v) const { return (pixelToSource * Vec3(u, v, 1.0)).norm(); }
};

/// The rays of `camera` for the pose T_Patient^Source (no checks: call checkDrrInputs first).
DrrRays makeDrrRays(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource);

/// Slab test: narrows the parameter interval [t0, t1] (in/out) of the line p + t d to the
/// part inside the axis-aligned box [lo, hi]. Returns false when nothing of positive length
/// is left (the line misses the box, only touches it, or the box lies outside [t0, t1]).
/// An axis with d = 0 keeps the interval when p lies within its slab and empties it otherwise.
bool clipToBox(const Vec3& p, const Vec3& d, const Vec3& lo, const Vec3& hi, double& t0, double& t1);

} // namespace mtfn
