#pragma once
// The one place a stored fluoroscopy image becomes the engine's line-integral image
// (Docs/Conventions.md, Docs/Formats.md): flip as carm.json says, then map display values to -ln(I / I0).
#include "Case/CaseData.h"

#include <opencv2/core.hpp>

namespace mtfn {

/// Line integral image (CV_32F) from an image as stored. Display images map to
/// -ln(I / I0): attenuating-dark images store the transmitted intensity I, attenuating-
/// bright ones store I0 - I. I0 "max" is the image maximum. I is clamped to
/// [floor, I0] so the logarithm stays finite, floor = min(0.5, 1e-3 I0): half a count
/// for count images, a thousandth of I0 for normalised ones. Throws InputError when the size differs from
/// carm.json's image_size or a value is not finite.
cv::Mat toLineIntegral(const cv::Mat& stored, const CArmSpec& carm, const std::string& what = "fluoro image");

/// The stored image re-oriented as carm.json's "flip" says (flips are their own inverse).
cv::Mat applyFlip(const cv::Mat& image, CArmSpec::Flip flip);

} // namespace mtfn
