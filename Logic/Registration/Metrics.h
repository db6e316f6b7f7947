#pragma once
// Registration error metrics (Docs/Algorithms.md §14, Docs/Formats.md `mtfn evaluate`). Pure
// functions on plain values; the truth G and the estimate T are T_Patient^Source.
//
// - mTRE = mean_i ||T p_i - G p_i|| (3D, mm).
// - mPD  = mean_i ||pi(T p_i) - pi(G p_i)|| in the *detector plane* (mm at z = SID, i.e.
//   pixel distance times pixel spacing; not divided by the magnification).
// - mRPD (the seed paper's wording, Docs/Algorithms.md §14): the distance from the true 3D target
//   G p_i to the ray from the source (the origin of Source) through the registered
//   projection pi(T p_i), i.e. through T p_i: ||(I - d d^T) G p_i||, d = T p_i / ||T p_i||.
//   Insensitive to a depth error along the ray.
// - C-arm rotation error: the angle of R_hat R^T (deg); translation error: the distance
//   between the FG origins in Source coordinates, ||t_hat - t|| (mm).
#include "Geometry/CArmCamera.h"

#include <optional>
#include <vector>

namespace mtfn {

/// InputError for no targets, a non-rigid pose or a target at z <= 0 in Source (mPD).
double meanTargetRegistrationError(const std::vector<Vec3>& targetsPatient, const Mat4& truthPatientToSource,
                                   const Mat4& estimatePatientToSource);
double meanProjectionDistance(const std::vector<Vec3>& targetsPatient, const Mat4& truthPatientToSource,
                              const Mat4& estimatePatientToSource, const CArmCamera& camera);
double meanReprojectionDistance(const std::vector<Vec3>& targetsPatient, const Mat4& truthPatientToSource,
                                const Mat4& estimatePatientToSource);
/// Angle of R_hat R^T in degrees.
double rotationErrorDeg(const Mat4& truthFGToSource, const Mat4& estimateFGToSource);
/// Distance between the translations (the FG origin in Source coordinates), mm.
double translationErrorMm(const Mat4& truthFGToSource, const Mat4& estimateFGToSource);

/// The evaluation of one result; a field is absent when its inputs are (no targets, no
/// PatientToSource in the result, no FGToSource in the result).
struct RegistrationMetrics {
  std::optional<double> mTRE, mPD, mRPD;
  std::optional<bool> success; ///< mPD < successThresholdMm
  std::optional<double> carmRotationErrorDeg, carmTranslationErrorMm;
  int nTargets = 0;
};

constexpr double kSuccessMpdMm = 5.0;

RegistrationMetrics evaluateRegistration(const std::vector<Vec3>& targetsPatient, const CArmCamera& camera,
                                         const Mat4& truthPatientToSource, const Mat4& truthFGToSource,
                                         const std::optional<Mat4>& estimatePatientToSource,
                                         const std::optional<Mat4>& estimateFGToSource,
                                         double successThresholdMm = kSuccessMpdMm);

} // namespace mtfn
