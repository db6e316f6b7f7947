#pragma once
// The planes of a frame's fiducial layout, found from the centres alone (not from the
// frame file's layer names), so that any two-layer or multi-plane frame is handled alike:
// the prior-free matcher forms its similarity hypotheses within a plane, and a match whose
// spheres all lie in one plane is refused (its pose has two mirror-tilted solutions).
#include "Case/CaseData.h"

#include <vector>

namespace mtfn {

/// A plane holding several fiducials (FG frame, mm).
struct FiducialPlane {
  std::vector<int> members;      ///< indices into frame.fiducials, ascending
  Vec3 normal{0, 0, 1};          ///< unit, pointing to +z_FG (toward the patient)
  Vec3 e1{1, 0, 0}, e2{0, 1, 0}; ///< in-plane axes, e1 x e2 = normal; e1, e2 = x, y for a plane normal to z
  double thicknessMm = 0;        ///< largest distance of a member from the fitted plane
  /// In-plane coordinates (mm) of a point: (e1 . X, e2 . X); (x, y) for a plane normal to z.
  Vec2 coordinates(const Vec3& X) const { return {e1.dot(X), e2.dot(X)}; }
};

/// Planes with at least `minMembers` fiducials whose centres lie within `toleranceMm` of
/// the plane, most populated first, each fiducial in at most one plane. Only planes whose
/// normal is within `maxTiltDeg` of z_FG count: the C-arm sees the frame from below, so a
/// plane on edge to the beam projects to a line and cannot seed a similarity hypothesis.
std::vector<FiducialPlane> fiducialPlanes(const FrameDefinition& frame, double toleranceMm = 0.5, int minMembers = 4,
                                          double maxTiltDeg = 45);

/// Flatness of a point set: its thickness over its extent (smallest over largest singular
/// value of the centred points); 0 for coplanar points, ~0.5 or more for a compact 3D set.
/// Fewer than 3 points count as flat (0).
double flatness(const std::vector<Vec3>& points);

} // namespace mtfn
