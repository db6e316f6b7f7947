#pragma once
// Sphere centroids from a CT (HU), and their identification against a definition (the 19
// aluminium fiducials of the mounting frame or the 13 acetal spheres of the pyramid).
// Positions are in the CT's physical space (LPS, mm); definitions are in FG (mm).
//
// Extraction (Docs/Algorithms.md §1, "CT centroid extraction"):
//  1. Threshold from the histogram (5 HU bins, binomial smoothing): L_t = the mode inside
//     the caller's expected HU window [lo, hi] of the target material (the spheres' core);
//     L_b = the highest-HU histogram peak below lo that holds at least as many voxels as
//     the target's mode (a bulk material: plates, pyramid body, acetal when the target is
//     aluminium, air); threshold t = (L_t + L_b) / 2, the half-way level of the edge
//     between the spheres and that material. The caller may impose t instead.
//  2. 6-connected components of {HU > t} (flood fill on the voxel grid).
//  3. Gates: binary volume within +-volumeTolerance of (4/3) pi r^3; peak HU inside
//     [lo, hi] (so aluminium is never taken for acetal, nor the reverse); no voxel farther
//     than 1.25 r + one voxel diagonal from the centroid (no wires or plates); not
//     touching the grid border (a cut sphere has a biased centroid).
//  4. Centroid = mean of voxel-centre physical positions weighted by (HU - t)+.
#include "Calibration/PointMatching.h"
#include "Case/CaseData.h"
#include "Volume/Volume.h"

#include <optional>
#include <string>
#include <vector>

namespace mtfn {

struct SphereExtractionOptions {
  double expectedLowHU = 0; ///< window of the target material's core HU
  double expectedHighHU = 0;
  double nominalDiameterMm = 0;
  double volumeTolerance = 0.4;      ///< relative, on (4/3) pi r^3
  std::optional<double> thresholdHU; ///< imposes t instead of the histogram rule
};

/// The default window for spheres of nominal CT number `hu` (as a definition states it):
/// [0.6 hu, 1.6 hu]. For acetal (340 HU) that is 204..544, above acrylic (~120); for
/// aluminium (2200 HU) 1320..3520, above acetal and the FG's coil traces (~1200).
SphereExtractionOptions sphereOptionsFor(double nominalHU, double diameterMm);

struct ExtractedSphere {
  Vec3 centerMm{0, 0, 0}; ///< LPS, intensity-weighted
  double volumeMm3 = 0;   ///< binary volume above the threshold
  double peakHU = 0;
  int voxels = 0;
};

struct SphereExtractionResult {
  std::vector<ExtractedSphere> spheres;
  double thresholdHU = 0;
  double targetLevelHU = 0;     ///< L_t
  double backgroundLevelHU = 0; ///< L_b
  int components = 0;           ///< connected components above the threshold
  int rejectedVolume = 0, rejectedPeak = 0, rejectedShape = 0, rejectedBorder = 0;
  /// One line for logs: threshold, levels, counts of components and rejections.
  std::string summary() const;
};

/// Throws InputError for a bad window/diameter or an unusable volume geometry,
/// ProcessingError when no voxel lies in the expected window.
SphereExtractionResult extractSpheres(const VolumeF& ct, const SphereExtractionOptions& options);

/// A sphere of a definition, in the definition's frame (FG, mm).
struct DefinitionSphere {
  int id = 0;
  Vec3 center{0, 0, 0};
  double diameter = 0;
};
std::vector<DefinitionSphere> frameSpheres(const FrameDefinition& frame);
std::vector<DefinitionSphere> pyramidSpheres(const PyramidDefinition& pyramid);

struct SphereIdentification {
  SphereExtractionResult extraction;
  /// Definition id of each extracted sphere (extraction.spheres order), -1 for none.
  std::vector<int> ids;
  Mat4 definitionToCT = Mat4::Identity(); ///< T_Definition^CT, fitted on all matched spheres
  double rmsMm = 0;                       ///< RMS of ||T d_i - c_i|| over the matched spheres
  std::vector<int> missingIds;            ///< definition ids with no extracted sphere
  /// CT centroid of definition sphere k (definition order); NaN when missing.
  std::vector<Vec3> centroidOfDefinition;
  std::vector<double> residualsMm; ///< per definition sphere (NaN when missing)
};

/// Extract the spheres of `definition` from `ct` and identify them without relying on
/// their order (PointMatching.h). Throws ProcessingError when too few are found or the
/// fit is not within match.maxRmsMm.
SphereIdentification identifySpheres(const VolumeF& ct, const std::vector<DefinitionSphere>& definition,
                                     const SphereExtractionOptions& extraction, const PointMatchOptions& match = {});

} // namespace mtfn
