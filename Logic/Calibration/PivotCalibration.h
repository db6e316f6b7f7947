#pragma once
// Pivot calibration of a tracked tool (stylus, needle): the tool is pivoted about its tip,
// which rests in a divot, while the tracker records T_Tool^MT ("StylusToTracker"). Every
// pose k satisfies R_k r + t_k = p, with r the tip in the tool frame and p the pivot point
// in the tracker frame, so [R_k  -I][r; p] = -t_k stacked over k is solved by linear least
// squares (SVD; Docs/Algorithms.md §6). Units: mm, the reported angles in degrees.
//
// Behaviour modelled on SlicerIGT's Pivot Calibration (through IGSIO's
// vtkIGSIOPivotCalibrationAlgo): at least 10 poses, a minimum orientation variation,
// optional rejection of outlier poses (residual above mean + 3 standard deviations) and
// a tip frame whose +z axis points from the tool origin to the tip. See
// Docs/Calibration.md for the protocol and the reasoning behind each threshold.
#include "Geometry/RigidTransform.h"

#include <vector>

namespace mtfn {

struct PivotCalibrationOptions {
  int minPoses = 10; ///< as SlicerIGT
  /// Largest rotation angle between any two poses must reach this (SlicerIGT: 15 deg).
  double minRotationSpreadDeg = 15;
  /// RMS rotation about the worst-covered direction (see weakestAxisSpreadDeg) must reach
  /// this: pivoting in one plane only (or spinning about the shaft) leaves the tip
  /// unobservable along the rotation axis.
  double minWeakestAxisSpreadDeg = 3;
  /// Reject poses whose tip residual exceeds max(mean + 3 SD, 3 RMS, outlierFloorMm) of
  /// the kept ones, refit, and repeat until nothing changes (at most
  /// `maxOutlierIterations` times). Plus/SlicerIGT use mean + 3 SD alone, which also trims
  /// ~0.5% of good poses from the tail of Gaussian tracker noise at every iteration; the
  /// 3 RMS floor keeps those (a Gaussian 3D residual exceeds 3 RMS with probability 1e-5)
  /// while a slipped tip or a tracker glitch, many RMS away, still goes. The rejected
  /// poses are reported.
  bool removeOutliers = true;
  int maxOutlierIterations = 5;
  /// Never reject a pose whose residual is below this (mm): tracker jitter is not an outlier.
  double outlierFloorMm = 0.5;
  /// Refuse (ProcessingError) when more than this fraction of the poses are outliers: the
  /// tip was not held in one place.
  double maxOutlierFraction = 0.2;
  /// Refuse (ProcessingError) when the RMS error over the kept poses exceeds this (mm): the
  /// tip moved in the divot, or the tool bends; such a tip offset would misplace the
  /// needle by millimetres.
  double maxRmsErrorMm = 2.0;
};

struct PivotCalibrationResult {
  Vec3 tipInTool{0, 0, 0};      ///< r: the tip in the tool frame (mm)
  Vec3 pivotInTracker{0, 0, 0}; ///< p: the pivot point in MT (mm)
  /// T_ToolTip^Tool ("StylusTipToStylus"): translation r; rotation with +z along r (from
  /// the tool origin toward the tip), x from the tool's x axis (y when x is within 20 deg
  /// of r), as Plus/SlicerIGT define the tip frame. Identity rotation when |r| ~ 0.
  Mat4 tipToTool = Mat4::Identity();
  double rmsErrorMm = 0;  ///< RMS over the kept poses of ||R_k r + t_k - p||
  double meanErrorMm = 0; ///< mean of the same distances (SlicerIGT's "calibration error")
  double maxErrorMm = 0;
  std::vector<double> residualsMm; ///< per input pose (outliers included)
  std::vector<int> outliers;       ///< indices of the rejected poses
  int posesUsed = 0;
  double rotationSpreadDeg = 0; ///< largest angle between two poses
  /// sqrt of the smallest eigenvalue of I - M^T M, M the mean of the rotation matrices
  /// R_k: the tip's least-squares precision in its worst direction scales with its inverse.
  /// For small deviations w_k from the mean orientation, I - M^T M ~ cov-form
  /// E[|w|^2 I - w w^T], so this is the RMS rotation about the axes that move the tip in
  /// its least-observed direction (0 for rotation about a single axis).
  double weakestAxisSpreadDeg = 0;
};

/// Pivot calibration from tool poses T_Tool^MT (all valid; drop non-OK tracker frames
/// before). InputError: fewer than minPoses poses or a non-rigid matrix (index named).
/// ProcessingError: too little rotation (the spread is reported), too many outliers, or
/// an RMS error above maxRmsErrorMm.
PivotCalibrationResult calibratePivot(const std::vector<Mat4>& toolToTracker,
                                      const PivotCalibrationOptions& options = {});

/// T_ToolTip^Tool for a tip offset r, oriented as described in PivotCalibrationResult.
Mat4 tipFrameFromOffset(const Vec3& tipInTool);

/// Largest angle (rad) between the rotations of any two poses.
double maxPairwiseRotationAngle(const std::vector<Mat4>& poses);

} // namespace mtfn
