#include "Navigation/ToolPose.h"

#include "Core/Error.h"

namespace mtfn {

Mat4 toolToPatient(const Mat4& patientToSource, const Mat4& fgToSource, const Mat4& trackerToFG,
                   const Mat4& toolToTracker) {
  return invertRigid(patientToSource) * fgToSource * trackerToFG * toolToTracker;
}

ToolInPatient toolInPatient(const Mat4& toolToPatientT, const Vec3& tipInTool, const Vec3& shaftInTool,
                            const std::optional<Vec3>& target) {
  if ((tipInTool - shaftInTool).norm() < 1e-9)
    throw InputError("tool tip and shaft point coincide: the needle has no direction");
  ToolInPatient r;
  r.toolToPatient = toolToPatientT;
  r.tip = transformPoint(toolToPatientT, tipInTool);
  r.direction = (r.tip - transformPoint(toolToPatientT, shaftInTool)).normalized();
  if (target) {
    r.tipToTarget = *target - r.tip;
    r.targetDistanceMm = r.tipToTarget->norm();
  }
  return r;
}

} // namespace mtfn
