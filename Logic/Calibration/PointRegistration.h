#pragma once
// Paired-point rigid registration (Arun 1987 / Umeyama 1991, Docs/Algorithms.md §1): the rigid
// transform T that maps a "moving" point set onto a "fixed" one, x_fixed ~ T x_moving.
// For the tracker calibration the moving set is the stylus-digitised sphere centres in MT
// and the fixed set their CT centroids in FG, so T = T_MT^FG ("TrackerToFG"). Units: mm.
#include "Geometry/RigidTransform.h"

#include <vector>

namespace mtfn {

struct PointRegistrationOptions {
  /// Refuse (ProcessingError) when sigma2/sigma1 of the cross-covariance H is below this:
  /// the points are (nearly) collinear and the rotation about their line is undetermined.
  /// sigma2/sigma1 ~ (lateral spread / spread along the line)^2, so 1e-4 means a lateral
  /// RMS spread under 1% of the length.
  double minSingularRatio = 1e-4;
  /// Flag (scaleSuspicious) when Umeyama's scale differs from 1 by more than this: a
  /// mm/m, inch/mm or voxel/mm mix-up gives factors of 2 to 1000, while noise of 0.25 mm on
  /// points spread over 100 mm moves the scale by ~0.2%.
  double scaleTolerance = 0.01;
  /// Compute the leave-one-out TRE (N extra fits of N-1 points).
  bool leaveOneOut = true;
};

struct PointRegistrationResult {
  Mat4 movingToFixed = Mat4::Identity(); ///< T, x_fixed = T x_moving (det R = +1)
  double freMm = 0;                      ///< RMS of the residuals over the points with weight > 0
  std::vector<double> residualsMm;       ///< ||T p_i - q_i|| for every point (also weight 0)
  /// ||T_(-i) p_i - q_i|| with T_(-i) fitted without point i (a TRE estimate); NaN where the
  /// other points cannot be fitted (fewer than 3, or degenerate). Empty when not computed.
  std::vector<double> treLeaveOneOutMm;
  double treLeaveOneOutRmsMm = 0; ///< RMS of the finite leave-one-out errors (NaN if none)
  double scale = 1;               ///< Umeyama's similarity scale (a units check)
  bool scaleSuspicious = false;   ///< |scale - 1| > options.scaleTolerance
  Vec3 singularValues{0, 0, 0};   ///< of H / sum(w), mm^2, descending
  int pointsUsed = 0;             ///< points with weight > 0
};

/// Weighted rigid fit of `moving` onto `fixed` (same length, paired by index). Weights
/// (default all 1) must be finite and >= 0; points of weight 0 take no part in the fit
/// but get a residual. Throws InputError for fewer than 3 weighted points, mismatched
/// sizes, non-finite coordinates or bad weights; ProcessingError for a collinear or
/// otherwise degenerate configuration (the message gives sigma2/sigma1).
PointRegistrationResult registerPoints(const std::vector<Vec3>& moving, const std::vector<Vec3>& fixed,
                                       const std::vector<double>& weights = {},
                                       const PointRegistrationOptions& options = {});

/// The closed-form fit alone (no checks beyond degeneracy, no statistics), for inner
/// loops such as correspondence search: returns false when sigma2/sigma1 of H is below
/// `minSingularRatio` or all points coincide.
bool fitRigid(const std::vector<Vec3>& moving, const std::vector<Vec3>& fixed, const std::vector<double>& weights,
              Mat4& movingToFixed, double minSingularRatio = 1e-4);

} // namespace mtfn
