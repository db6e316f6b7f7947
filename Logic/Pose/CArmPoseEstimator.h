#pragma once
// C-arm pose from one fluoroscopic image of the mounting frame: detect the fiducials,
// match them to the frame definition, fit the projection matrix P by DLT (2D navigation)
// and the pose T_FG^Source by PnP with the nominal intrinsics (3D navigation), and check
// the DLT's intrinsics against the nominal SID.
#include "Case/CaseData.h"
#include "Core/RunControl.h"
#include "Detection/FiducialDetector.h"
#include "Pose/FiducialMatcher.h"
#include "Pose/MatchReport.h"
#include "Pose/ProjectionDlt.h"

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace mtfn {

struct CArmPoseOptions {
  /// Rough prior T_FG^Source (previous frame, nominal set-up); absent: prior-free matching.
  std::optional<Mat4> priorFGToSource;
  /// Source-to-frame distance range (mm) bounding the expected blob sizes without a prior.
  double minDepth = 300, maxDepth = 950;
  FiducialMatchOptions matching;
  double thresholdSigma = 4;
  int lowFiducialCount = 12;  ///< fewer matched fiducials set the flag low_fiducial_count
  double sidTolerance = 0.05; ///< relative SID disagreement of the DLT that sets sid_mismatch...
  double sidSignificance = 3; ///< ...when also beyond this many of its jackknife sd (else the note "SID not verified")
  int threads = 0;            ///< threads for detection and matching (0 = all cores; matching.threads, when set, wins)
  /// With a prior, detection searches only the box around its predicted fiducials widened
  /// by this many of the largest expected diameters (the whole image when that finds no
  /// match); 0 searches the whole image.
  double priorSearchDiameters = 6;
  /// A view that matches fewer than lowFiducialCount fiducials, or misses more than one (and
  /// 10 %) of those its pose expects in view, is detected again
  /// with the FG's coil traces removed (FiducialDetectionOptions::traceLengthDiameters =
  /// this, Docs/Pose.md "Detection"), and the better match kept; 0: never.
  double traceRetry = 1.3;
};

struct CArmPoseEstimate {
  std::vector<FiducialDetection> detections;
  std::vector<int> fiducialIds;       ///< ids of the matched fiducials
  std::vector<Vec2> uv;               ///< their detected centres (px)
  Mat4 FGToSource = Mat4::Identity(); ///< PnP, nominal K
  double pnpRmsPx = 0;
  std::optional<DltResult> dlt; ///< absent when the pairs cannot define P (< 6 or coplanar)
  std::optional<CameraDecomposition> dltCamera;
  double dltSid = 0; ///< SID implied by the DLT's focal length (mm)
  /// Its jackknife standard deviation (mm; dltImpliedSid), computed only when dltSid is more
  /// than sidTolerance off (else NaN); infinity: unknown.
  double dltSidSd = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> flags; ///< low_fiducial_count, dlt_unavailable, sid_mismatch
  std::vector<std::string> notes; ///< human-readable: the flags' reasons, and "SID not verified" (no flag)
  bool cancelled = false;         ///< the call was cancelled (RunControl): nothing else holds
  /// Why no pose was given (tryEstimateCArmPose only; estimateCArmPose throws it): fewer
  /// than 6 consistent fiducials, a flat set, an ambiguous labelling, a mirrored image.
  /// Empty when posed; then nothing below `report` but the detections holds.
  std::string refusal;
  bool mirrored = false;      ///< the refusal is a mirrored image (set carm.json "flip")
  bool tracesRemoved = false; ///< the detections are the trace-removing retry's (CArmPoseOptions::traceRetry)
  /// The view's account (Pose/MatchReport.h): spheres expected in view under the pose,
  /// detected, matched, each other blob rejected and why (size, reprojection, gate), the
  /// missed ids; for a refusal, the matcher's reason.
  FiducialMatchReport report;
  bool posed() const { return refusal.empty() && !cancelled; }
  /// P for navigation: the DLT's when available, else K [R|t] of the PnP pose.
  Mat34 projection(const CArmCamera& camera) const { return dlt ? dlt->P : camera.projectionMatrix(FGToSource); }
};

/// The same as estimateCArmPose, but a view that gives no pose is returned refused (with
/// `refusal`, `mirrored`, `report` and the detections) instead of thrown: for callers that
/// report every view (`mtfn pose`, the pose study). Bad input still throws InputError.
CArmPoseEstimate tryEstimateCArmPose(const cv::Mat& lineIntegral, const CArmCamera& camera,
                                     const FrameDefinition& frame, const CArmPoseOptions& options = {},
                                     const cv::Mat& residual = cv::Mat(), const RunControl& control = {});

/// Throws ProcessingError when no pose can be given: fewer than 4 fiducials matched, or
/// an image that is stored mirrored (with the reason, so the user can set carm.json flip);
/// the message carries the refusal and the view's report (tryEstimateCArmPose).
/// `control`: progress (stage "pose": detection, matching, DLT) and cancellation, polled
/// between those steps; a cancelled call returns an estimate with only `cancelled` set.
CArmPoseEstimate estimateCArmPose(const cv::Mat& lineIntegral, const CArmCamera& camera, const FrameDefinition& frame,
                                  const CArmPoseOptions& options = {}, const cv::Mat& residual = cv::Mat(),
                                  const RunControl& control = {});

} // namespace mtfn
