#pragma once
// Where the mounting frame shows in a fluoroscopy image but not in the patient CT: the
// aluminium fiducials, the FG's coil traces and the edges of its plates. Their strong
// edges would pull the DRR toward them, so the similarity leaves them out (Docs/Algorithms.md §8,
// "mask"). The regions are drawn where a C-arm pose T_FG^Source (PnP) projects them.
#include "Case/CaseData.h"
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

namespace mtfn {

struct FrameMaskOptions {
  bool fiducials = true, coils = true, plateEdges = true;
  /// px added to every region: covers the pose's reprojection error and the 3x3 Sobel and
  /// 5x5 smoothing support of the similarity at full resolution.
  double marginPx = 2;
  double coilWidthMm = 0.8; ///< projected width of a coil trace (its diameter in the FG slab)
};

/// CV_8UC1 of the camera's size: 255 = used by the similarity, 0 = frame. Parts behind
/// the source (z <= 0) are skipped. Throws InputError for a non-rigid pose.
cv::Mat frameMask(const FrameDefinition& frame, const CArmCamera& camera, const Mat4& FGToSource,
                  const FrameMaskOptions& options = {});

} // namespace mtfn
