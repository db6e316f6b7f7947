#pragma once
// The poses of a simulated evaluation case, from the description a user gives: C-arm
// angles, SID/SOD, a patient movement on the table and an initialisation error.
//
// Frames: Patient = the CT's physical LPS space. Table = an LPS-aligned frame fixed to the
// table (and the FG on it) in which the unmoved patient is the identity. The C-arm is
// placed in Table by its angles about the isocentre; the FG lies under the table, its
// origin `fgDepth` mm posterior of the isocentre, axes nominal (Docs/Conventions.md).
#include "Geometry/RigidTransform.h"

#include <cstdint>

namespace mtfn {

struct CaseScenario {
  double primaryDeg = 0, secondaryDeg = 0;  ///< LAO/RAO (> 0 LAO), CRA/CAU (> 0 CRA)
  double sod = 600;                         ///< mm, source to isocentre
  Vec3 isocentreOffset{0, 0, 0};            ///< mm (Table), from the CT centre
  double fgDepth = 170;                     ///< mm posterior of the isocentre
  Vec3 patientShift{0, 0, 0};               ///< mm (Table), patient movement
  Vec3 patientRotationDeg{0, 0, 0};         ///< about the CT centre, Euler x-y-z (Table axes)
  double initErrorMm = 5, initErrorDeg = 3; ///< size of the init.json perturbation
  std::uint64_t seed = 1;                   ///< direction of the init perturbation
};

struct CasePoses {
  Mat4 patientToSource, FGToSource;
  Mat4 patientToFG;     ///< truth: (T_FG^Source)^-1 T_Patient^Source
  Mat4 initPatientToFG; ///< the truth perturbed by exactly initErrorMm / initErrorDeg about the CT centre
};

/// ctCentre: physical centre of the CT (mm, LPS). Throws InputError for sod <= 0 or
/// non-finite values.
CasePoses makeCasePoses(const CaseScenario& scenario, const Vec3& ctCentre);

} // namespace mtfn
