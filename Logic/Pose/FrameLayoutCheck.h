#pragma once
// Whether a frame's fiducial layout can be matched without a prior, view by view, before
// anyone builds it (`mtfn frame check`; Docs/FrameDesign.md "Checking a layout"): the
// layout is projected noise-free over a grid of C-arm angles, and the prior-free matcher
// (Pose/FiducialMatcher.h) is asked for the true labelling and for the best wrong one,
// directly and on the mirrored image. The margin (px at the stated camera) is how badly the
// wrong labelling's pose explains the blobs the truth explains exactly: the RMS over them
// of the distance to its nearest predicted sphere, each capped at one blob diameter. A
// symmetric layout has a wrong pose that explains every blob (margin ~0), a periodic one a
// wrong labelling of most of them (its share); both are refused, as is a layout too flat
// for the DLT or without a plane of four spheres to seed the search.
#include "Case/CaseData.h"
#include "Geometry/CArmCamera.h"
#include "Pose/FramePlanes.h"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace mtfn {

struct FrameCheckOptions {
  /// The stated camera (px, mm): margins and separations are in its pixels.
  CArmCamera camera{1017, 1017, 1000.0, Vec2(0.29, 0.29)};
  double sourceToFrameMm = 430; ///< focal spot to the frame's centre (SOD 600, FG 170 mm below the isocentre)
  double maxAngleDeg = 40;      ///< views LAO/RAO and CRA/CAU within +-this, about the frame's centre
  double stepDeg = 10;
  double minMarginPx = 3; ///< required margin of the true labelling over the best wrong one
  /// Refused when a wrong labelling explains this share of the blobs in view (a periodic
  /// layout: with part of the frame outside the image the shifted labelling explains it all).
  double maxWrongShare = 0.6;
  double minFlatness = 0.1; ///< required thickness / extent of the whole layout (Pose/FramePlanes.h flatness)
  int minPairs = 6;         ///< a wrong labelling counts from this many spheres (the matcher refuses fewer)
  int threads = 0;          ///< 0 = all cores (the views run in parallel; the result does not depend on it)
};

struct FrameCheckView {
  double primaryDeg = 0, secondaryDeg = 0;
  int inView = 0;             ///< spheres projected without touching another blob
  bool trueLabelling = false; ///< the matcher returned the truth
  bool matched = false;       ///< it returned a labelling or a refusal (not nothing at all)
  bool wrongAccepted = false; ///< it returned a wrong labelling (the worst outcome)
  double marginPx = std::numeric_limits<double>::infinity(); ///< of the best wrong labelling (inf: none of minPairs)
  size_t wrongPairs = 0;                                     ///< its size
  double wrongShare = 0;        ///< the largest share of the blobs a wrong labelling explains
  bool wrongIsMirrored = false; ///< it explains the mirrored image
  double separationPx = 0;      ///< smallest gap between two blobs' edges (< 0: they overlap)
};

struct FrameCheckReport {
  std::vector<FrameCheckView> views;
  int worst = -1;           ///< index of the view of the smallest margin
  int closest = -1;         ///< index of the view of the smallest separation
  int viewsWithOverlap = 0; ///< views where two blobs touch
  double flatness = 0;      ///< of the whole layout
  std::vector<FiducialPlane> planes;
  int viewsUnmatched = 0;            ///< views (>= minPairs blobs) where the matcher gave no labelling
  std::vector<std::string> problems; ///< each a reason to refuse the layout
  std::vector<std::string> notes;    ///< what the user should know but does not refuse it
  bool ok() const { return problems.empty(); }
};

/// Throws InputError for a frame with fewer than minPairs fiducials or invalid options.
FrameCheckReport checkFrameLayout(const FrameDefinition& frame, const FrameCheckOptions& options = {});

} // namespace mtfn
