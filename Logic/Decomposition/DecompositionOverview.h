#pragma once
// A picture of one decomposition for people: input | residual | artifact-free side by
// side, each windowed for display (attenuation dark, as on the C-arm's monitor), the kept
// fiducials circled (green: modelled, orange: inpainted), the coil stretches drawn thin.
#include "Decomposition/FluoroDecomposition.h"

#include <opencv2/core.hpp>

namespace mtfn {

/// 8-bit BGR, three panels of the input's size scaled by `scale` (0 < scale <= 1).
cv::Mat decompositionOverview(const cv::Mat& lineIntegral, const FluoroDecomposition& d, double scale = 0.5);

} // namespace mtfn
