#pragma once
// The C-arm pose with the detector run on the decomposition's residual (the fiducials and
// coil traces without the anatomy), as the paper does: one call for `mtfn pose` or the
// registration to use instead of estimateCArmPose on the raw image.
#include "Decomposition/FluoroDecomposition.h"
#include "Pose/CArmPoseEstimator.h"

namespace mtfn {

/// Decompose `lineIntegral` (the classical method, sizes from the camera, the frame and the
/// prior when options.priorFGToSource is set), then estimateCArmPose on the image with the
/// residual. `decomposition`, when not null, receives the decomposition. Throws as
/// estimateCArmPose does.
CArmPoseEstimate estimateCArmPoseOnResidual(const cv::Mat& lineIntegral, const CArmCamera& camera,
                                            const FrameDefinition& frame, const CArmPoseOptions& options = {},
                                            FluoroDecomposition* decomposition = nullptr);

} // namespace mtfn
