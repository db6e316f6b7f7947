#pragma once
// Down-sampling level k of an image, the pixel side of CArmCamera::atLevel (Docs/Conventions.md
// "Levels"): crop to k * floor(W/k) x k * floor(H/k), then average k x k blocks, so that a
// level pixel's centre is where atLevel's camera puts it. One rule for detection and
// registration.
#include <opencv2/core.hpp>

namespace mtfn {

/// Average k x k blocks after cropping to k * floor(W/k) x k * floor(H/k); k <= 1 is a copy.
cv::Mat downsampleLevel(const cv::Mat& image, int k);

/// A fixed image at a level: the block average (level 1: the image itself) as CV_32F.
/// Throws InputError for an empty or multi-channel image.
cv::Mat fixedImageAtLevel(const cv::Mat& fullResolution, int level);

/// A CV_8UC1 mask (!= 0 = used) at a level: a level pixel is used when more than half of
/// its block is (255, else 0). An empty mask stays empty; another type is an InputError.
cv::Mat maskAtLevel(const cv::Mat& mask, int level);

} // namespace mtfn
