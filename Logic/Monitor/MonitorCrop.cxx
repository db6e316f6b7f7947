// The fluoroscopic region is told from the monitor around it by its difference from the
// monitor's background (the modal grey of the frame's border): overlay text is thin and
// is removed by a morphological opening far wider than any stroke, the largest remaining
// component with its holes filled (dark or bright parts of the image inside it) is the
// region, and its fill ratios tell a rectangle from an image intensifier's circle.
#include "Monitor/MonitorCrop.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace mtfn {

bool MonitorCrop::hasFlag(const std::string& f) const {
  return std::find(flags.begin(), flags.end(), f) != flags.end();
}

cv::Mat monitorGrey(const cv::Mat& frame) {
  if (frame.empty()) throw InputError("the monitor frame is empty");
  if (frame.depth() != CV_8U && frame.depth() != CV_16U)
    throw InputError("the monitor frame must be 8- or 16-bit (got OpenCV depth " + std::to_string(frame.depth()) + ")");
  cv::Mat g;
  switch (frame.channels()) {
    case 1: g = frame; break;
    case 3: cv::cvtColor(frame, g, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(frame, g, cv::COLOR_BGRA2GRAY); break;
    default:
      throw InputError("the monitor frame has " + std::to_string(frame.channels()) + " channels (1, 3 or 4 expected)");
  }
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 257.0);
  return g;
}

namespace {

/// The modal grey value of the frame's outermost 2 pixels and the fraction of them near it.
std::pair<int, double> borderBackground(const cv::Mat& g, double tolerance) {
  std::vector<int> hist(256, 0);
  int n = 0;
  const int b = std::min({2, g.rows, g.cols});
  for (int r = 0; r < g.rows; ++r) {
    const uchar* p = g.ptr<uchar>(r);
    const bool edgeRow = r < b || r >= g.rows - b;
    for (int c = 0; c < g.cols; ++c) {
      if (!edgeRow && c >= b && c < g.cols - b) c = g.cols - b;
      ++hist[p[c]];
      ++n;
    }
  }
  const int mode = static_cast<int>(std::max_element(hist.begin(), hist.end()) - hist.begin());
  int near = 0;
  for (int v = 0; v < 256; ++v)
    if (std::abs(v - mode) <= tolerance) near += hist[v];
  return {mode, n ? double(near) / n : 0.0};
}

} // namespace

MonitorCrop findFluoroRegion(const cv::Mat& frame, const MonitorCropOptions& o) {
  const cv::Mat g = monitorGrey(frame);
  MonitorCrop crop;
  double lo = 0, hi = 0;
  cv::minMaxLoc(g, &lo, &hi);
  if (hi - lo <= 2 * o.backgroundTolerance) {
    const double mean = cv::mean(g)[0];
    crop.flags = {"no_fluoro_region", mean < 8 ? "black_frame" : mean > 247 ? "saturated_frame" : "uniform_frame"};
    return crop;
  }
  const auto [bg, borderFraction] = borderBackground(g, o.backgroundTolerance);
  if (borderFraction < 0.8) {
    // No uniform monitor border: the grabbed frame is the fluoroscopic image itself.
    crop.found = true;
    crop.rect = {0, 0, g.cols, g.rows};
    crop.mask = cv::Mat(g.size(), CV_8U, cv::Scalar(255));
    crop.flags = {"no_monitor_border"};
    return crop;
  }

  cv::Mat diff;
  cv::absdiff(g, cv::Scalar(bg), diff);
  cv::Mat fg = diff > o.backgroundTolerance;
  // Close small gaps (noise, JPEG), then open far wider than any text stroke.
  cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
  // Odd: OpenCV's dilation does not reflect the kernel, so an even one shifts the result by a pixel.
  const int k = std::max(7, static_cast<int>(std::lround(std::min(g.cols, g.rows) / 60.0))) | 1;
  cv::morphologyEx(fg, fg, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {k, k}));

  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  for (int i = 1; i < n; ++i)
    if (best < 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  if (best < 0 || stats.at<int>(best, cv::CC_STAT_AREA) < o.minAreaFraction * g.total()) {
    crop.flags = {"no_fluoro_region"};
    return crop;
  }
  // Holes filled: parts of the image that look like the background inside the region.
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(labels == best, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  size_t ci = 0;
  for (size_t i = 1; i < contours.size(); ++i)
    if (contours[i].size() > contours[ci].size()) ci = i;
  cv::Mat filled = cv::Mat::zeros(g.size(), CV_8U);
  cv::drawContours(filled, contours, static_cast<int>(ci), cv::Scalar(255), cv::FILLED);
  const cv::Rect box = cv::boundingRect(contours[ci]);
  const double area = cv::countNonZero(filled);

  crop.found = true;
  crop.rect = box;
  const double rectFill = area / box.area();
  const double side = std::max(box.width, box.height);
  const double circleFill = area / (CV_PI * 0.25 * side * side);
  const bool square = std::abs(box.width - box.height) <= 0.03 * side + 2;
  if (rectFill > 0.97) {
    crop.shape = MonitorCrop::Shape::Rectangle;
    crop.mask = cv::Mat(box.size(), CV_8U, cv::Scalar(255));
  } else if (square && circleFill > 0.95 && circleFill < 1.04) {
    // Centre and radius from the filled disc's moments and area: sub-pixel, unlike the
    // bounding box.
    const cv::Moments m = cv::moments(filled, true);
    crop.shape = MonitorCrop::Shape::Circle;
    crop.circleCentre = {m.m10 / m.m00, m.m01 / m.m00};
    crop.circleRadius = std::sqrt(area / CV_PI);
    crop.mask = cv::Mat::zeros(box.size(), CV_8U);
    // One pixel inside the edge, which blends the image with the background.
    cv::circle(crop.mask, cv::Point2d(crop.circleCentre.x - box.x, crop.circleCentre.y - box.y),
               std::max(1, static_cast<int>(std::floor(crop.circleRadius - 1))), cv::Scalar(255), cv::FILLED,
               cv::LINE_8);
    crop.flags.push_back("distortion_uncorrected");
  } else {
    crop.shape = MonitorCrop::Shape::Irregular;
    crop.mask = filled(box).clone();
    crop.flags.push_back("irregular_field");
  }
  return crop;
}

MonitorCrop cropFromRectangle(cv::Size frameSize, const cv::Rect& rect) {
  if (rect.width <= 0 || rect.height <= 0 || rect.x < 0 || rect.y < 0 || rect.x + rect.width > frameSize.width ||
      rect.y + rect.height > frameSize.height)
    throw InputError("the fluoro rectangle [" + std::to_string(rect.x) + ", " + std::to_string(rect.y) + ", " +
                     std::to_string(rect.width) + ", " + std::to_string(rect.height) + "] is not inside the frame of " +
                     std::to_string(frameSize.width) + " x " + std::to_string(frameSize.height) + " px");
  MonitorCrop crop;
  crop.found = true;
  crop.rect = rect;
  crop.mask = cv::Mat(rect.size(), CV_8U, cv::Scalar(255));
  crop.flags = {"configured"};
  return crop;
}

MonitorCrop cropForLayout(const cv::Mat& frame, const MonitorLayout& layout, const MonitorCropOptions& options) {
  if (!layout.fluoroRegion) return findFluoroRegion(frame, options);
  if (frame.empty()) throw InputError("the monitor frame is empty");
  return cropFromRectangle(frame.size(), pixelRegion(*layout.fluoroRegion, frame.size(), "layout fluoro_region"));
}

cv::Mat croppedFluoro(const cv::Mat& frame, const MonitorCrop& crop) {
  if (!crop.found) throw InputError("no fluoroscopic region to crop");
  cv::Mat out;
  monitorGrey(frame)(crop.rect).convertTo(out, CV_32F);
  return out;
}

} // namespace mtfn
