#pragma once
// Analytic line integrals of the mounting frame as the simulator sees it: aluminium
// spheres (exact chord lengths, supersampled over each pixel), the two plates (exact box
// chords) and the FG's coil traces (thin cylinders in the slab's mid-plane). Exact
// geometry here is what lets tests compare detected blobs with true projections.
#include "Case/CaseData.h"
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

namespace mtfn {

struct FrameMaterials {
  double muAluminium = 0.062;  ///< 1/mm, Al at about 70 keV (NIST: 0.23 cm^2/g x 2.70 g/cm^3)
  double muCoil = 0.035;       ///< 1/mm, copper-epoxy windings averaged over a trace
  double coilRadius = 0.4;     ///< mm, radius of a coil trace
  double muWater = 0.0194;     ///< 1/mm, for the plates' HU
  int sphereSupersampling = 4; ///< sub-rays per axis over pixels a sphere's projection touches
  bool plates = true, coils = true, fiducials = true;
};

/// Line integral image (CV_32F, camera size, rows = v) of the frame for the pose
/// T_FG^Source. Rays run from the focal spot to each pixel centre.
cv::Mat frameLineIntegral(const FrameDefinition& frame, const CArmCamera& camera, const Mat4& FGToSource,
                          const FrameMaterials& materials = {});

/// Length (mm) of the chord of the segment o + t d, t in [0, 1], through a sphere.
double sphereChord(const Vec3& o, const Vec3& d, const Vec3& centre, double radius);

} // namespace mtfn
