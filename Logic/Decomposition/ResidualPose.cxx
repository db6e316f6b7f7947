#include "Decomposition/ResidualPose.h"

namespace mtfn {

CArmPoseEstimate estimateCArmPoseOnResidual(const cv::Mat& L, const CArmCamera& cam, const FrameDefinition& frame,
                                            const CArmPoseOptions& options, FluoroDecomposition* decomposition) {
  DecompositionOptions d =
      decompositionOptionsFor(cam, frame, options.priorFGToSource, options.minDepth, options.maxDepth);
  d.detection.thresholdSigma = options.thresholdSigma;
  d.threads = options.threads;
  FluoroDecomposition dec = decomposeFluoro(L, d);
  CArmPoseEstimate est = estimateCArmPose(L, cam, frame, options, dec.residual);
  if (decomposition) *decomposition = std::move(dec);
  return est;
}

} // namespace mtfn
