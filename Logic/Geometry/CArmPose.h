#pragma once
// Nominal C-arm poses from gantry angles (Docs/Conventions.md "C-arm angles"), for simulators, the naive
// baseline and descriptions. Algorithms work with matrices, never with these angles.
#include "Geometry/RigidTransform.h"

namespace mtfn {

/// T_Source^LPS for a patient lying supine, head first, in a frame whose axes are LPS
/// (x to the patient's left, y posterior, z to the head); angles in radians.
/// primary > 0 is LAO (detector toward the patient's left), secondary > 0 is CRA (detector
/// toward the head); the source lies at `sod` mm from `isocentre` along the principal ray.
/// At 0/0 (AP) the source is posterior: +z_Source = anterior, +y_Source = feet, +x_Source = right.
Mat4 sourceToLPSFromAngles(double primary, double secondary, double sod, const Vec3& isocentre);

/// The gantry angles (radians) of a source orientation: the inverse of the rotation of
/// sourceToLPSFromAngles (R_Source^LPS = Rz(primary) Rx(-secondary) R_AP), exact for any
/// |secondary| < 90 deg. A rotation no pair of angles gives (a source rolled about its
/// principal ray) is mapped to the angles of its principal ray.
struct GantryAngles {
  double primary = 0, secondary = 0; ///< radians, LAO > 0, CRA > 0
};
GantryAngles anglesFromSourceToLPS(const Mat3& sourceToLPSRotation);

/// T_FG^LPS of the nominal set-up: +x_FG to the patient's left, +y_FG to the head,
/// +z_FG anterior (toward the patient), FG origin at `originLPS`.
Mat4 fgToLPSNominal(const Vec3& originLPS);

} // namespace mtfn
