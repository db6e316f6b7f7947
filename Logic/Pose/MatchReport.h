#pragma once
// What happened to each blob and each sphere in one view, for the user and the pose study
// (Docs/Pose.md "Matching"): the spheres the pose expects in the image, the blobs detected,
// those matched, and why each other blob was rejected.
#include "Case/CaseData.h"
#include "Detection/FiducialDetector.h"
#include "Geometry/CArmCamera.h"
#include "Pose/FiducialMatcher.h"

#include <string>
#include <vector>

namespace mtfn {

struct FiducialMatchReport {
  /// Spheres whose whole blob lies inside the image under the match's pose, touching no
  /// other blob (-1: no pose); those that overlap another are counted apart.
  int expectedInView = -1;
  int overlapping = 0;
  int detected = 0;
  int matched = 0;
  enum class Rejection {
    Gate,         ///< no sphere is predicted within a quarter diameter: a distractor or an unknown blob
    Size,         ///< at a predicted sphere, but its size is off by more than maxSizeError
    Reprojection, ///< at a predicted sphere and of its size, but beyond the pose's reprojection gate
    Taken,        ///< at a sphere another blob explains better
    NoPose        ///< nothing to compare with: the view was refused or nothing matched
  };
  struct RejectedBlob {
    int detection = 0; ///< index into the detections
    Rejection why = Rejection::NoPose;
    int nearestId = -1;    ///< id of the nearest predicted sphere (-1: none)
    double distancePx = 0; ///< to it
    double sizeRatio = 0;  ///< detected / expected diameter
  };
  std::vector<RejectedBlob> rejected;
  std::vector<int> missedIds; ///< expected in view, not matched
  std::string refusal;        ///< the matcher's reason, when it refused
  bool mirrored = false;
  int count(Rejection r) const;
  /// "19 in view, 21 detected, 18 matched; rejected: 2 gate, 1 size; missed ids 4"
  std::string summary() const;
};

const char* rejectionName(FiducialMatchReport::Rejection r);

/// The report of a match (from matchFiducials or matchFiducialsWithoutPrior) on these
/// detections, with the options the match used.
FiducialMatchReport reportMatch(const std::vector<FiducialDetection>& detections, const FrameDefinition& frame,
                                const CArmCamera& camera, const FiducialMatch& match,
                                const FiducialMatchOptions& options = {});

} // namespace mtfn
