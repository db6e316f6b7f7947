#pragma once
// The FG's coil traces in a line-integral image: thin straight bright lines (a trace's
// chord adds, wherever it crosses the anatomy). Chosen over a morphological or
// directional-filter estimate because the traces are regular (long straight stretches of
// one cross-section) and faint (often below the quantum noise of one pixel): detected as
// lines by a Hough vote of the ridge pixels along their own orientation, each stretch's
// cross-profile is then averaged over its whole length (hundreds of pixels: the noise
// drops by their square root), with the anatomy's own slope removed along the way, and
// rendered back. No coil layout is assumed: loops, grids and any pattern of straight
// stretches are found; a spiral is followed by its chords (Docs/Decomposition.md).
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

#include <vector>

namespace mtfn {

struct CoilTraceOptions {
  /// Projected width of one trace (px, full resolution): the trace's diameter times the
  /// magnification over the pixel spacing (0.8 mm x 1.3 / 0.29 mm ~ 3.6 px for the FG).
  double traceWidthPx = 4;
  /// Shortest straight stretch taken for a trace (px, full resolution).
  double minLengthPx = 80;
  /// A stretch's averaged cross-profile must stand this many of its own noise sigmas
  /// above the background, and be symmetric (an anatomy's step edge is not).
  double minProfileSnr = 6;
  /// Level for the line search (the profile is estimated at full resolution).
  int level = 2;
  int maxTraces = 32; ///< at most this many stretches (a loop has 4; 4 x as many candidate lines are examined)
  int threads = 0;    ///< for the candidate lines' first look (0 = all cores); the result does not depend on it
};

/// One straight stretch of trace.
struct CoilTrace {
  Vec2 a{0, 0}, b{0, 0}; ///< end points on the trace's centre line (px)
  /// Cross-profile (line integral) at signed distances (-half .. half) px from the centre
  /// line, in steps of profileStepPx.
  std::vector<float> profile;
  double profileStepPx = 0.25;
  double peak = 0; ///< profile maximum (line integral)
  double snr = 0;  ///< peak over the profile's noise sigma
};

struct CoilEstimate {
  cv::Mat image; ///< CV_32F, the traces' line integral (0 elsewhere)
  std::vector<CoilTrace> traces;
};

/// Estimate the traces in `lineIntegral` (CV_32F). `ignore` (optional CV_8U, non-zero =
/// skip) keeps pixels out of the search and the profiles (e.g. fiducial discs whose model
/// left a residual); the rendered traces cross them.
CoilEstimate estimateCoilTraces(const cv::Mat& lineIntegral, const CoilTraceOptions& options = {},
                                const cv::Mat& ignore = cv::Mat());

} // namespace mtfn
