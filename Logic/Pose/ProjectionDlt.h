#pragma once
// The 3x4 projection matrix P of a C-arm image from 2D-3D point pairs: normalised DLT
// (Hartley & Zisserman Alg. 7.1), its gold-standard refinement (reprojection error,
// Levenberg-Marquardt), and the decomposition P = K [R | t] (RQ with sign fixing).
// Points: u in full-resolution pixels, X in the frame the caller chose (FG, mm).
#include "Geometry/CArmCamera.h" // projectWith
#include "Geometry/RigidTransform.h"

#include <string>
#include <vector>

namespace mtfn {

struct DltOptions {
  bool normalize = true;       ///< Hartley normalisation; off only to show why it is needed
  bool refine = true;          ///< gold-standard LM refinement of the linear estimate
  double minConditioning = 10; ///< required sigma_11 / sigma_12 of the DLT system
};

struct DltResult {
  Mat34 P;          ///< scaled so that the third row of its left 3x3 has unit norm, det > 0
  Mat34 linearP;    ///< the linear DLT before refinement (same scaling)
  double rmsPx = 0; ///< RMS 2D reprojection distance of P (px)
  double linearRmsPx = 0;
  double conditioning = 0; ///< sigma_11 / sigma_12 of the normalised system
};

/// Throws ProcessingError, never a wrong matrix, when the pairs cannot define P: fewer
/// than 6, sizes that differ, non-finite values, all 3D points (nearly) coplanar or
/// collinear, or a system whose conditioning is below minConditioning.
DltResult estimateProjectionDlt(const std::vector<Vec2>& uv, const std::vector<Vec3>& X,
                                const DltOptions& options = {});

/// RMS 2D distance (px) between uv and the projections of X under P.
double reprojectionRms(const Mat34& P, const std::vector<Vec2>& uv, const std::vector<Vec3>& X);

struct CameraDecomposition {
  Mat3 K;                ///< upper triangular, K(2,2) = 1, positive diagonal
  Mat3 R;                ///< rotation of T_X^Source (det = +1 unless `mirrored`)
  Vec3 t;                ///< translation of T_X^Source (mm)
  Vec3 centre;           ///< focal spot in frame X (mm)
  bool mirrored = false; ///< det R = -1 after fixing signs: the image is stored mirrored
  Mat4 XToSource() const { return makeRigid(R, t); }
};

/// P = K [R | t], with P's sign chosen so that `frontPoint` (any point of the object) lies
/// in front of the camera. A left-handed result is reported through `mirrored`, not fixed.
CameraDecomposition decomposeProjection(const Mat34& P, const Vec3& frontPoint);

/// The SID a DLT implies (mm: its mean focal length times the pixel spacing) and how well the
/// pairs determine it: the jackknife standard deviation over the leave-one-out DLTs (linear,
/// unrefined, so it runs ~25 % above the refined DLT's true spread: measured 89 vs 72 mm at
/// 1 px noise). With raw-image detections scattering by a pixel, one view of this 60 mm frame
/// leaves the SID uncertain by several percent, so a fixed tolerance alone mistakes that
/// scatter for a misread SID.
struct DltSid {
  double sidMm = 0;
  /// Infinity (unknown) with fewer than 7 pairs or when leaving a point out makes the DLT
  /// degenerate (that point holds the geometry).
  double sdMm = 0;
};
/// Throws ProcessingError as estimateProjectionDlt does for the full set.
DltSid dltImpliedSid(const std::vector<Vec2>& uv, const std::vector<Vec3>& X, const Vec2& pixelSpacingMm);

} // namespace mtfn
