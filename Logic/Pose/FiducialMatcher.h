#pragma once
// 2D<->3D correspondence of the frame's fiducials without manual labels (Docs/Algorithms.md §3):
// predict-and-assign (Hungarian) iterated with the pose from a rough prior, and a
// prior-free search over plane-wise similarity hypotheses (two detections, two spheres of
// one plane of the layout, blob size consistent with the scale) refined the same way. The
// planes come from the fiducials' centres (Pose/FramePlanes.h), so any two-layer or
// multi-plane frame read from a frame file works alike. A match is refused rather than
// guessed (Docs/Pose.md "Matching"): too few pairs, a flat set, or, without a prior, a
// distinct labelling nearly as good.
#include "Case/CaseData.h"
#include "Detection/FiducialDetector.h"
#include "Geometry/CArmCamera.h"

#include <limits>
#include <string>
#include <vector>

namespace mtfn {

struct FiducialMatchOptions {
  double gateDiameters = 3.0; ///< assignment gate: predicted-detected distance < k expected diameters
  double sizeWeight = 1.0;    ///< weight of the relative size difference in the assignment cost
  int maxIterations = 10;
  double outlierPx = 3.0;     ///< final pairs must reproject within max(outlierPx, 4 robust sigma)
  double maxSizeError = 0.15; ///< final pairs: |detected - expected diameter| <= this fraction
  bool searchMirrored = true; ///< when the match is poor, test whether the image is mirrored
  /// Threads for the hypotheses' scores and the refinements from several starting poses
  /// (0 = all cores). The result does not depend on it.
  int threads = 0;
  /// Fewer consistent pairs are refused: four or five pairs fit some wrong labelling too.
  int minPairs = 6;
  /// Matched fiducials with flatness (Pose/FramePlanes.h) below this are refused as one
  /// plane (the DLT's coplanarity bound): two mirror-tilted poses fit them.
  double flatThreshold = 0.02;
  bool refuseFlat = true;
  /// Without a prior, a distinct labelling within this many pairs of the best (and fitting
  /// about as well: RMS below max(1.5 px, twice the best's)) makes the match ambiguous: refused.
  int ambiguityPairs = 2;
  /// Refine every hypothesis that contradicts a convincing answer, not only those whose
  /// start already explains nearly as many blobs: slower; for the frame-layout check,
  /// which wants the best wrong labelling of any size.
  bool exploreAlternatives = false;
};

struct FiducialMatch {
  std::vector<int> detection;         ///< per matched pair: index into the detections
  std::vector<int> fiducial;          ///< per matched pair: index into frame.fiducials
  Mat4 FGToSource = Mat4::Identity(); ///< PnP pose from the matched pairs (known K)
  double rmsPx = 0;                   ///< PnP reprojection RMS over the pairs
  bool mirrored = false;              ///< the best explanation needs a mirrored image (nothing else is set)
  /// Why no pairs are returned although some were found (too few, flat, ambiguous); empty
  /// when matched, mirrored, or when nothing consistent was found.
  std::string refusal;
  /// The runner-up: the best labelling found that contradicts the answer (0 pairs: none).
  size_t alternativePairs = 0;
  double alternativeRmsPx = std::numeric_limits<double>::infinity();
  Mat4 alternativeFGToSource = Mat4::Identity(); ///< its pose (when alternativePairs > 0)
  size_t size() const { return detection.size(); }
};

/// Iterated predict-and-assign from a prior pose T_FG^Source (for example the previous
/// frame's, or the nominal set-up). A global 2D offset between prediction and detections
/// is found first, so the prior may be off by several fiducial spacings. Returns no pairs
/// when nothing consistent was found, or with `refusal` set when too few or flat.
FiducialMatch matchFiducials(const std::vector<FiducialDetection>& detections, const FrameDefinition& frame,
                             const CArmCamera& camera, const Mat4& priorFGToSource,
                             const FiducialMatchOptions& options = {});

/// The same with no prior at all (robust fallback); also refuses an ambiguous match, and
/// reports a mirrored image (`mirrored`, no pairs) when the detections flipped in u are
/// explained far better.
FiducialMatch matchFiducialsWithoutPrior(const std::vector<FiducialDetection>& detections, const FrameDefinition& frame,
                                         const CArmCamera& camera, const FiducialMatchOptions& options = {});

} // namespace mtfn
