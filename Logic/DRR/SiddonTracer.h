#pragma once
// Exact radiological path (Siddon 1985, with the incremental voxel walk of Jacobs et al.
// 1998; Docs/Algorithms.md §7.3) through an attenuation volume: the line integral of the
// piecewise-constant field whose voxels are boxes bounded by the planes half a voxel
// either side of the voxel centres. Double precision, one ray at a time. Slow next to the
// ray caster, and meant to be: it is the reference the tests hold the ray caster to, and
// the exact projector of the simulator.
#include "DRR/AttenuationVolume.h"
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

namespace mtfn {

/// Line integral of mu (dimensionless, mu * mm) along the segment p1 -> p2 (Patient, LPS mm).
/// `voxelVisits`, when given, receives the number of voxels the walk stepped through
/// (including voxels touched for zero length where the ray crosses an edge or corner).
/// 0 for a segment that misses the volume. Throws InputError for an empty volume or
/// non-finite end points.
double siddonLineIntegral(const AttenuationVolume& volume, const Vec3& p1, const Vec3& p2, int* voxelVisits = nullptr);

/// Exact DRR: for every pixel of `camera` (any level), the line integral along the segment
/// from the focal spot to the pixel centre, for the pose T_Patient^Source. CV_32F,
/// rows = v, cols = u. With a mask (CV_8UC1, detector size) only pixels with mask != 0
/// are traced and the others are 0. threads: 0 = all cores. Bad input -> InputError
/// (see checkDrrInputs).
cv::Mat siddonDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                  int threads = 0, const cv::Mat& mask = cv::Mat());

} // namespace mtfn
