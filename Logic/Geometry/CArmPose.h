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

/// T_FG^LPS of the nominal set-up: +x_FG to the patient's left, +y_FG to the head,
/// +z_FG anterior (toward the patient), FG origin at `originLPS`.
Mat4 fgToLPSNominal(const Vec3& originLPS);

} // namespace mtfn
