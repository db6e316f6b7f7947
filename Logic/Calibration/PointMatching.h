#pragma once
// Correspondence between measured points (CT centroids, stylus dwells) and a known rigid
// configuration (a definition), without relying on their order: rigid motions keep
// distances, so every measured triangle is compared with the definition's triangles of
// the same side lengths; each such pair gives a rigid hypothesis (3-point fit), scored by
// how many definition points it brings within `inlierToleranceMm` of a measured point.
// The best hypothesis is refined by a least-squares fit on all its pairs
// (PointRegistration) and re-assigned until stable. Measured points that match nothing
// (spurious components, an extra stylus pause) are left unassigned. Units: mm.
#include "Geometry/RigidTransform.h"

#include <vector>

namespace mtfn {

struct PointMatchOptions {
  double inlierToleranceMm = 1.5; ///< a definition point mapped within this of a measured point matches it
  double maxRmsMm = 1.0;          ///< the final fit must be within this (RMS), else ProcessingError
  /// Fewest definition points that must be matched; 0 means max(4, ceil(0.75 N)).
  int minMatched = 0;
  int maxMeasured = 60; ///< more candidates than this is refused (search cost grows as M^3)
  /// Names of the definition points in messages (their ids); default: 1-based index.
  std::vector<int> labels;
};

struct PointMatchResult {
  std::vector<int> definitionOfMeasured; ///< per measured point: definition index, or -1
  std::vector<int> measuredOfDefinition; ///< per definition point: measured index, or -1
  Mat4 definitionToMeasured = Mat4::Identity();
  double rmsMm = 0;
  int matched = 0;
  std::vector<double> residualsMm; ///< per definition point, NaN when unmatched
};

/// Throws ProcessingError when fewer than minMatched definition points can be matched,
/// when two different poses explain the points equally well (a symmetric definition),
/// or when the refined fit exceeds maxRmsMm; InputError for non-finite points or too
/// many candidates. The messages say how many were found and which are missing.
PointMatchResult matchPointSets(const std::vector<Vec3>& measured, const std::vector<Vec3>& definition,
                                const PointMatchOptions& options = {});

} // namespace mtfn
