#pragma once
// A line-integral image as 8-bit grey for people to look at (previews, overlays): not data,
// nothing reads it back. One windowing for every picture the tool writes.
#include <opencv2/core.hpp>

namespace mtfn {

/// CV_8U of the same size: the image (any depth, single channel) windowed between its 1st
/// and 99th percentiles, attenuating objects (large line integrals) dark as on the C-arm's
/// monitor; values beyond the window saturate.
cv::Mat windowForDisplay(const cv::Mat& lineIntegral);

} // namespace mtfn
