#include "Monitor/ReadingCrossCheck.h"

#include "Core/Error.h"
#include "Geometry/CArmPose.h"

#include <cmath>

namespace mtfn {

ReadingCrossCheckOptions::ReadingCrossCheckOptions()
    : fgToTableRotation(fgToLPSNominal(Vec3::Zero()).topLeftCorner<3, 3>()) {}

namespace {

/// The difference of two angles in degrees, wrapped to [0, 180].
double angleApartDeg(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return d > 180 ? 360 - d : d;
}

} // namespace

ReadingCrossCheck crossCheckAngles(MonitorReading& reading, const Mat4& FGToSource, const ReadingCrossCheckOptions& o) {
  if (!FGToSource.allFinite() || !isRigid(FGToSource))
    throw InputError("angle cross-check: T_FG^Source is not a rigid transform");
  if (!(o.toleranceDeg > 0)) throw InputError("angle cross-check: the tolerance must be > 0 degrees");
  // R_Source^LPS = R_FG^LPS R_Source^FG.
  const Mat3 sourceToTable = o.fgToTableRotation * FGToSource.topLeftCorner<3, 3>().transpose();
  const GantryAngles a = anglesFromSourceToLPS(sourceToTable);
  ReadingCrossCheck out;
  out.primary.poseDeg = a.primary * 180 / M_PI;
  out.secondary.poseDeg = a.secondary * 180 / M_PI;
  for (FieldReading& f : reading.fields) {
    AngleCrossCheck* c = f.kind == MonitorFieldKind::Primary     ? &out.primary
                         : f.kind == MonitorFieldKind::Secondary ? &out.secondary
                                                                 : nullptr;
    if (!c || !f.valid || !f.value) continue;
    c->readDeg = f.value;
    if (angleApartDeg(*f.value, c->poseDeg) <= o.toleranceDeg) continue;
    c->disagrees = true;
    f.valid = false;
    f.value.reset();
    f.flags.push_back("disagrees_with_pose");
    reading.flags.push_back(f.name + ":disagrees_with_pose");
    (f.kind == MonitorFieldKind::Primary ? reading.primaryDeg : reading.secondaryDeg).reset();
  }
  return out;
}

} // namespace mtfn
