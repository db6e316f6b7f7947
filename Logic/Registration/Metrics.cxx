#include "Registration/Metrics.h"

#include "Core/Error.h"

#include <cmath>

namespace mtfn {
namespace {

void check(const std::vector<Vec3>& targets, const Mat4& a, const Mat4& b) {
  if (targets.empty()) throw InputError("registration metrics: no targets");
  for (const Mat4* T : {&a, &b}) {
    const std::string why = rigidTransformProblem(*T, 1e-6);
    if (!why.empty()) throw InputError("registration metrics: pose is not rigid: " + why);
  }
}

/// Point on the detector plane z = SID (x, y in mm) for a point in Source.
Vec2 detectorPlane(const Vec3& p, double sid) {
  if (!(p.z() > 0)) throw InputError("registration metrics: a target lies behind the source (z <= 0)");
  return Vec2(sid * p.x() / p.z(), sid * p.y() / p.z());
}

} // namespace

double meanTargetRegistrationError(const std::vector<Vec3>& targets, const Mat4& G, const Mat4& T) {
  check(targets, G, T);
  double s = 0;
  for (const Vec3& p : targets) s += (transformPoint(T, p) - transformPoint(G, p)).norm();
  return s / double(targets.size());
}

double meanProjectionDistance(const std::vector<Vec3>& targets, const Mat4& G, const Mat4& T,
                              const CArmCamera& camera) {
  check(targets, G, T);
  double s = 0;
  for (const Vec3& p : targets)
    s += (detectorPlane(transformPoint(T, p), camera.sid()) - detectorPlane(transformPoint(G, p), camera.sid())).norm();
  return s / double(targets.size());
}

double meanReprojectionDistance(const std::vector<Vec3>& targets, const Mat4& G, const Mat4& T) {
  check(targets, G, T);
  double s = 0;
  for (const Vec3& p : targets) {
    const Vec3 t = transformPoint(T, p);
    const double n = t.norm();
    if (!(n > 0)) throw InputError("registration metrics: a registered target lies at the source");
    const Vec3 d = t / n;
    const Vec3 g = transformPoint(G, p);
    s += (g - d * d.dot(g)).norm();
  }
  return s / double(targets.size());
}

double rotationErrorDeg(const Mat4& truth, const Mat4& estimate) {
  const Mat3 R = estimate.topLeftCorner<3, 3>() * truth.topLeftCorner<3, 3>().transpose();
  return rotationAngle(R) * 180.0 / M_PI;
}

double translationErrorMm(const Mat4& truth, const Mat4& estimate) {
  return (estimate.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm();
}

RegistrationMetrics evaluateRegistration(const std::vector<Vec3>& targets, const CArmCamera& camera,
                                         const Mat4& truthPatientToSource, const Mat4& truthFGToSource,
                                         const std::optional<Mat4>& estP2S, const std::optional<Mat4>& estFG2S,
                                         double successThresholdMm) {
  RegistrationMetrics m;
  m.nTargets = int(targets.size());
  if (estP2S && !targets.empty()) {
    m.mTRE = meanTargetRegistrationError(targets, truthPatientToSource, *estP2S);
    m.mPD = meanProjectionDistance(targets, truthPatientToSource, *estP2S, camera);
    m.mRPD = meanReprojectionDistance(targets, truthPatientToSource, *estP2S);
    m.success = *m.mPD < successThresholdMm;
  }
  if (estFG2S) {
    m.carmRotationErrorDeg = rotationErrorDeg(truthFGToSource, *estFG2S);
    m.carmTranslationErrorMm = translationErrorMm(truthFGToSource, *estFG2S);
  }
  return m;
}

} // namespace mtfn
