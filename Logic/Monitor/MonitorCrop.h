#pragma once
// The fluoroscopic image region of a grabbed monitor frame: found automatically (a
// rectangular flat-detector image, or the circular field of an image intensifier) or
// taken from a configured rectangle, with the field-of-view mask that detection and
// registration use. Plain values in and out; no file is touched here.
#include "Monitor/MonitorLayout.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace mtfn {

struct MonitorCrop {
  bool found = false; ///< false: no fluoroscopic region (see flags); rect and mask are empty
  enum class Shape { Rectangle, Circle, Irregular } shape = Shape::Rectangle;
  cv::Rect rect; ///< the crop, px of the frame (column, row of its top-left corner)
  /// CV_8U, rect.size(): 255 inside the field of view (the circle of an image intensifier,
  /// the whole rectangle of a flat detector), 0 outside.
  cv::Mat mask;
  cv::Point2d circleCentre; ///< Circle only: frame px
  double circleRadius = 0;  ///< Circle only: px
  /// "distortion_uncorrected" (an image-intensifier field: its pincushion and S-distortion
  /// are not corrected here), "irregular_field", "no_monitor_border" (the frame is the
  /// fluoroscopic image itself), "no_fluoro_region", "black_frame", "saturated_frame",
  /// "uniform_frame", "configured" (taken from the layout or a given rectangle).
  std::vector<std::string> flags;
  int background = 0; ///< the monitor's background grey (0..255) the region was told from
  bool hasFlag(const std::string& f) const;
};

struct MonitorCropOptions {
  /// A pixel differs from the monitor's background when its grey value differs by more
  /// than this (0..255 scale).
  double backgroundTolerance = 10;
  /// The region must cover at least this fraction of the frame.
  double minAreaFraction = 0.05;
  /// The region is found on every decimation-th pixel (frames of >= 64 x decimation px),
  /// then a rectangle's edges or a circle's rim are placed at full resolution; 1: all on
  /// the full frame (an irregular field always is).
  int decimation = 4;
};

/// Find the fluoroscopic region of an 8- or 16-bit grey or BGR frame. An empty frame or an
/// unsupported type is an InputError; a frame without a region returns found = false with
/// flags naming why (never throws for that).
MonitorCrop findFluoroRegion(const cv::Mat& frame, const MonitorCropOptions& options = {});

/// A configured rectangle (px) as a crop; a rectangle not inside the frame is an InputError.
MonitorCrop cropFromRectangle(cv::Size frameSize, const cv::Rect& rect);
/// The layout's fluoro_region when it has one, else findFluoroRegion.
MonitorCrop cropForLayout(const cv::Mat& frame, const MonitorLayout& layout, const MonitorCropOptions& options = {});

/// The frame as one grey channel, CV_8U (BGR by luminance; 16-bit scaled by 1/257).
cv::Mat monitorGrey(const cv::Mat& frame);

/// The cropped fluoroscopic image as CV_32F grey (the frame's grey values, 0..255 for an
/// 8-bit frame), pixels outside the mask kept as they are (use the mask to ignore them).
cv::Mat croppedFluoro(const cv::Mat& frame, const MonitorCrop& crop);

} // namespace mtfn
