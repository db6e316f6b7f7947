#pragma once
// 2D<->3D correspondence of the frame's fiducials without manual labels (algorithms.md §3):
// predict-and-assign (Hungarian) iterated with the pose from a rough prior, and a
// prior-free search over layer-wise similarity hypotheses (two detections, two spheres of
// one layer, blob size consistent with the scale) refined the same way.
#include "Case/CaseData.h"
#include "Detection/FiducialDetector.h"
#include "Geometry/CArmCamera.h"

#include <vector>

namespace mtfn {

struct FiducialMatchOptions {
  double gateDiameters = 3.0;   ///< assignment gate: predicted-detected distance < k expected diameters
  double sizeWeight = 1.0;      ///< weight of the relative size difference in the assignment cost
  int maxIterations = 10;
  double outlierPx = 3.0;       ///< final pairs must reproject within max(outlierPx, 4 robust sigma)
  double maxSizeError = 0.15;   ///< final pairs: |detected - expected diameter| <= this fraction
  bool searchMirrored = true;   ///< when the match is poor, test whether the image is mirrored
  /// Threads for the hypotheses' scores and the refinements from several starting poses
  /// (0 = all cores). The result does not depend on it.
  int threads = 0;
};

struct FiducialMatch {
  std::vector<int> detection;   ///< per matched pair: index into the detections
  std::vector<int> fiducial;    ///< per matched pair: index into frame.fiducials
  Mat4 FGToSource = Mat4::Identity(); ///< PnP pose from the matched pairs (known K)
  double rmsPx = 0;             ///< PnP reprojection RMS over the pairs
  bool mirrored = false;        ///< the best explanation needs a mirrored image (nothing else is set)
  size_t size() const { return detection.size(); }
};

/// Iterated predict-and-assign from a prior pose T_FG^Source (for example the previous
/// frame's, or the nominal set-up). A global 2D offset between prediction and detections
/// is found first, so the prior may be off by several fiducial spacings. Returns fewer
/// than 4 pairs when nothing consistent was found.
FiducialMatch matchFiducials(const std::vector<FiducialDetection>& detections, const FrameDefinition& frame,
                             const CArmCamera& camera, const Mat4& priorFGToSource,
                             const FiducialMatchOptions& options = {});

/// The same with no prior at all (robust fallback).
FiducialMatch matchFiducialsWithoutPrior(const std::vector<FiducialDetection>& detections, const FrameDefinition& frame,
                                         const CArmCamera& camera, const FiducialMatchOptions& options = {});

} // namespace mtfn
