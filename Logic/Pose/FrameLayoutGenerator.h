#pragma once
// Random irregular fiducial layouts for users who build a new frame (`mtfn frame
// generate`): drawn under spacing rules, kept only when checkFrameLayout passes.
#include "Pose/FrameLayoutCheck.h"

namespace mtfn {

/// A random layout: spheres on planes z = planeZ[k] (FG, mm), counts[k] on each, centres
/// within +-halfExtent in x and y, at least minSpacing apart on a plane and minCrossSpacing
/// apart in (x, y) across planes. Plates and materials are copied from `like`.
struct FrameLayoutSpec {
  std::vector<int> counts{10, 9};
  std::vector<double> planeZ{0, 40};
  double halfExtent = 26, diameter = 4, minSpacing = 13, minCrossSpacing = 8;
};

/// One draw (no check). Throws InputError when the spec cannot be met (too many spheres
/// for the extent and spacings). Planes below the middle z are written "bottom", the rest "top".
FrameDefinition randomFrameLayout(const FrameLayoutSpec& spec, const FrameDefinition& like, std::uint64_t seed);

/// Draws until checkFrameLayout passes (at most maxAttempts), returning the layout and its
/// report; throws ProcessingError when none passed.
FrameDefinition proposeFrameLayout(const FrameLayoutSpec& spec, const FrameDefinition& like, std::uint64_t seed,
                                   const FrameCheckOptions& options, FrameCheckReport& report, int maxAttempts = 20);

} // namespace mtfn
