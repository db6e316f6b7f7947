#include "Simulation/CaseScenario.h"

#include "Core/Error.h"
#include "Geometry/CArmPose.h"

#include <cmath>
#include <random>

namespace mtfn {

namespace {
constexpr double kDeg = M_PI / 180.0;

/// Rigid motion rotating by R about `centre`, then translating by t.
Mat4 aboutCentre(const Mat3& R, const Vec3& centre, const Vec3& t) { return makeRigid(R, centre - R * centre + t); }

Vec3 randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> N;
  Vec3 v;
  do v = Vec3(N(rng), N(rng), N(rng));
  while (v.norm() < 1e-6);
  return v.normalized();
}
} // namespace

CasePoses makeCasePoses(const CaseScenario& s, const Vec3& c) {
  const bool finite = std::isfinite(s.primaryDeg) && std::isfinite(s.secondaryDeg) && std::isfinite(s.sod) &&
                      s.isocentreOffset.allFinite() && std::isfinite(s.fgDepth) && s.patientShift.allFinite() &&
                      s.patientRotationDeg.allFinite() && std::isfinite(s.initErrorMm) &&
                      std::isfinite(s.initErrorDeg) && c.allFinite();
  if (!finite) throw InputError("case scenario: a value is not finite");
  if (s.sod <= 0) throw InputError("case scenario: SOD must be > 0 mm");
  if (s.initErrorMm < 0 || s.initErrorDeg < 0) throw InputError("case scenario: init errors must be >= 0");

  const Vec3 iso = c + s.isocentreOffset;
  const Mat4 sourceToTable = sourceToLPSFromAngles(s.primaryDeg * kDeg, s.secondaryDeg * kDeg, s.sod, iso);
  const Mat4 fgToTable = fgToLPSNominal(iso + Vec3(0, s.fgDepth, 0));
  const Mat4 patientToTable = aboutCentre(rotationFromEulerXYZ(s.patientRotationDeg * kDeg), c, s.patientShift);

  CasePoses p;
  const Mat4 tableToSource = invertRigid(sourceToTable);
  p.patientToSource = tableToSource * patientToTable;
  p.FGToSource = tableToSource * fgToTable;
  p.patientToFG = invertRigid(fgToTable) * patientToTable;
  // Perturb in Patient coordinates about the CT centre: the init's error at the centre
  // is exactly initErrorMm, its rotation error exactly initErrorDeg.
  std::mt19937_64 rng(s.seed);
  const Mat3 dR = Eigen::AngleAxisd(s.initErrorDeg * kDeg, randomUnit(rng)).toRotationMatrix();
  const Vec3 dt = s.initErrorMm * randomUnit(rng);
  p.initPatientToFG = p.patientToFG * aboutCentre(dR, c, dt);
  return p;
}

} // namespace mtfn
