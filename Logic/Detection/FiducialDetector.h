#pragma once
// 2D detection of the mounting frame's aluminium spheres in a fluoroscopic image, in the
// line-integral domain where a sphere is a positive bump (Docs/Algorithms.md §2). Candidates
// come from a scale-space blob measure (the weaker Hessian curvature at scales matched to
// the expected diameters, on down-sampled copies) of the image with its background
// removed by a grey top-hat (or of the decomposition's residual when one exists), are
// gated by size, circularity and elongation, and are refined at full resolution with a
// profile-weighted centroid above a locally fitted background plane.
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

#include <vector>

namespace mtfn {

struct FiducialDetection {
  Vec2 uv; ///< sub-pixel centre, full-resolution pixels
  /// Apparent diameter (px): the fitted sphere's (raw image; tied to the median of the
  /// image's blobs within ~4%) or from the weighted second moment (residual image).
  double diameterPx = 0;
  double circularity = 0; ///< 4 pi A / P^2 of the candidate's half-maximum contour (1 for a disc)
  double strength = 0;    ///< line integral above background summed over the blob (px)
  double elongation = 1;  ///< ratio of the blob's principal second moments (sqrt): 1 for a disc
};

struct FiducialDetectionOptions {
  /// Expected apparent diameters (px, full resolution). Derive them from the geometry:
  /// D * SID / z / s for the nearest and farthest layer (the nearer layer looks larger).
  /// A wide range costs little but admits more candidates.
  double minDiameterPx = 8, maxDiameterPx = 40;
  /// Candidate threshold: the blob measure must exceed k robust sigmas of its scale's
  /// Laplacian-of-Gaussian noise (and a twentieth of the image's strongest response).
  double thresholdSigma = 4;
  double minCircularity = 0.6; ///< half-maximum contour gate (digitised small discs score 0.7-0.9)
  /// Strongest candidates refined, at most: bounds the time and what the matcher must sort
  /// out when the anatomy is busy (19 fiducials plus spurious blobs).
  int maxCandidates = 60;
  double maxElongation = 1.3; ///< refined-blob gate: two merged spheres are elongated
  /// The frame's brightest expected sphere peak over its faintest (mu x diameter of each
  /// sphere's material and size, Case/SphereMaterial.h): 1 when all are alike. The peak
  /// gate (55% of the strongest blobs') is lowered by it.
  double peakSpread = 1;
  /// Detection level: 0 = automatic (the largest k in {1, 2, 4, 8} keeping the smallest
  /// expected blob >= 5 px across), else the factor k.
  int level = 0;
  /// Trace removal (Detection/TracePattern.h): line openings of this many maxDiameterPx
  /// (longer than any sphere's blob; 1.3 works) find the FG's coil traces and other long
  /// thin structures, which are then removed from the candidates' feature and modelled in
  /// the fits' windows; 0 (the default) turns it off. Off, the detection is exactly the
  /// previous one; on, anatomy at low dose can lose spheres (the raw-torso test at 2000
  /// photons), so the pose estimator turns it on only for a view that matched poorly
  /// without it (CArmPoseOptions::traceRetry).
  double traceLengthDiameters = 0;
  /// Threads for the per-candidate refinement (0 = all cores). The result does not depend on it.
  int threads = 0;
};

/// Detect sphere blobs in a line-integral image (CV_32F). `residual`, when not empty, is
/// the decomposition's artefact image (same size, line-integral domain) and is searched
/// instead, without background removal. Overlapping pairs (two blobs merged: too large, not circular) are dropped.
std::vector<FiducialDetection> detectFiducials(const cv::Mat& lineIntegral,
                                               const FiducialDetectionOptions& options = {},
                                               const cv::Mat& residual = cv::Mat());

} // namespace mtfn
