#pragma once
// 3D navigation (Eq. 2 of the paper, Docs/Conventions.md "Transforms"): the tracked tool in
// the patient's CT,
//   T_Tool^Patient = (T_Patient^Source)^-1 T_FG^Source T_MT^FG T_Tool^MT,
// and the distance of its tip to a planned target. Pure functions of plain transforms.
#include "Geometry/RigidTransform.h"

#include <optional>

namespace mtfn {

/// Eq. 2: ToolToPatient from PatientToSource (the fluoro-CT registration), FGToSource (the
/// C-arm pose), TrackerToFG (the tracker calibration) and ToolToTracker (the tracker's
/// sample). All rigid, mm.
Mat4 toolToPatient(const Mat4& patientToSource, const Mat4& fgToSource, const Mat4& trackerToFG,
                   const Mat4& toolToTracker);

/// The tool in the CT: its tip (Patient mm, LPS), the unit direction the needle points to
/// (from its shaft point toward the tip) and the tip's distance to a planned target.
struct ToolInPatient {
  Mat4 toolToPatient = Mat4::Identity();
  Vec3 tip{0, 0, 0};                      ///< Patient mm
  Vec3 direction{0, 0, 1};                ///< unit, shaft -> tip, Patient frame
  std::optional<double> targetDistanceMm; ///< |tip - target|, when a target is given
  std::optional<Vec3> tipToTarget;        ///< target - tip (Patient mm)
};

/// tipInTool / shaftInTool: the tip (pivot calibration) and a point up the shaft in the tool
/// frame (mm); they must differ.
ToolInPatient toolInPatient(const Mat4& toolToPatient, const Vec3& tipInTool, const Vec3& shaftInTool,
                            const std::optional<Vec3>& targetPatient = std::nullopt);

} // namespace mtfn
