#pragma once
// 2D images from and to files: PNG and TIFF (8/16-bit) through OpenCV, MetaImage
// (.mha/.mhd, any scalar type incl. float) through ITK. Images are single-channel
// cv::Mat of CV_32F in the engine: row 0 first, column = u, row = v (Docs/Conventions.md).
#include <opencv2/core.hpp>

#include <string>

namespace mtfn {

/// Read a single-channel image as CV_32F holding the stored values (no scaling).
/// Colour PNG/TIFF files are refused unless all colour channels are equal (then one is
/// kept) and any alpha channel is fully opaque. A 3D file (MHA with more than one
/// slice, multi-page TIFF) is refused. Errors: InputError naming the path.
cv::Mat readImage(const std::string& path);

enum class ImageDepth { UInt8, UInt16, Float32 };

/// Write a CV_32F image. MHA: float32 as is (or the requested depth). PNG/TIFF: UInt8 or
/// UInt16 with values rounded; values outside the depth's range are an InputError.
/// TIFF also stores Float32 as is; PNG with Float32 is an InputError.
/// Written to a temporary name, read back (the encoders do not report a full disk), then renamed.
void writeImage(const cv::Mat& image, const std::string& path, ImageDepth depth = ImageDepth::Float32);

/// Write an 8-bit BGR picture (an overlay for people, not data) as PNG, atomically.
void writeColorImage(const cv::Mat& bgr, const std::string& path);

} // namespace mtfn
