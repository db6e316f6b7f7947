#pragma once
// C-arm pose T_X^Source from 2D-3D pairs with known intrinsics (OpenCV): SQPnP, the
// globally optimal solver (any configuration, >= 4 points, planar included), then
// Levenberg-Marquardt on the reprojection error.
#include "Geometry/CArmCamera.h"

#include <vector>

namespace mtfn {

struct PnPResult {
  Mat4 XToSource = Mat4::Identity(); ///< T_X^Source (mm)
  double rmsPx = 0;                  ///< RMS 2D reprojection distance (px)
};

/// uv in pixels of `camera`, X in frame X (mm). Throws ProcessingError for fewer than 4
/// pairs, non-finite values, or a solution with points behind the source.
PnPResult solvePnP(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& camera);

/// Both poses of a planar target (IPPE): under near-orthographic views, as a C-arm has
/// of a small plate, the two mirror-tilted poses fit almost equally well and only other
/// points can tell them apart. Each is refined by LM. Throws as solvePnP; the points
/// must be coplanar.
std::vector<PnPResult> solvePlanarPnP(const std::vector<Vec2>& uv, const std::vector<Vec3>& X,
                                      const CArmCamera& camera);

/// Same, starting from a pose guess (refinement only; for tracking across frames).
PnPResult refinePnP(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const CArmCamera& camera,
                    const Mat4& guess);

} // namespace mtfn
