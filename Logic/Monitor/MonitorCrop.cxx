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

/// The modal grey value of the frame's outermost 2 pixels and the fraction of them near
/// it (of the full-resolution frame, also when the region is searched on a decimated copy:
/// a region may come within a few pixels of the frame's edge).
std::pair<int, double> borderBackground(const cv::Mat& frame, double tolerance) {
  std::vector<int> hist(256, 0);
  int n = 0;
  const int b = std::min({2, frame.rows, frame.cols});
  auto count = [&](const cv::Rect& r) {
    if (r.width <= 0 || r.height <= 0) return;
    const cv::Mat g = monitorGrey(frame(r));
    for (int y = 0; y < g.rows; ++y) {
      const uchar* p = g.ptr<uchar>(y);
      for (int x = 0; x < g.cols; ++x) ++hist[p[x]], ++n;
    }
  };
  count({0, 0, frame.cols, b});
  if (frame.rows > b) count({0, frame.rows - b, frame.cols, b});
  count({0, b, b, frame.rows - 2 * b});
  if (frame.cols > b) count({frame.cols - b, b, b, frame.rows - 2 * b});
  const int mode = static_cast<int>(std::max_element(hist.begin(), hist.end()) - hist.begin());
  int near = 0;
  for (int v = 0; v < 256; ++v)
    if (std::abs(v - mode) <= tolerance) near += hist[v];
  return {mode, n ? double(near) / n : 0.0};
}

} // namespace

/// The region on one grey image (the frame, or its decimated copy): the whole algorithm.
static MonitorCrop regionOfGrey(const cv::Mat& g, const std::pair<int, double>& border, const MonitorCropOptions& o) {
  MonitorCrop crop;
  double lo = 0, hi = 0;
  cv::minMaxLoc(g, &lo, &hi);
  if (hi - lo <= 2 * o.backgroundTolerance) {
    const double mean = cv::mean(g)[0];
    crop.flags = {"no_fluoro_region", mean < 8 ? "black_frame" : mean > 247 ? "saturated_frame" : "uniform_frame"};
    return crop;
  }
  const auto [bg, borderFraction] = border;
  crop.background = bg;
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
  // Close small gaps (noise, JPEG), then open far wider than any text stroke (on a
  // decimated frame, o.decimation, the kernels shrink with it).
  const int f = std::max(1, o.decimation);
  const int close = f > 1 ? 3 : 5;
  cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {close, close}));
  // Odd: OpenCV's dilation does not reflect the kernel, so an even one shifts the result by a pixel.
  const int k = std::max(f > 1 ? 3 : 7, static_cast<int>(std::lround(std::min(g.cols, g.rows) / 60.0))) | 1;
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

namespace {

/// One pixel's grey value, as monitorGrey computes it (BGR by luminance, 16-bit / 257).
double greyAt(const cv::Mat& frame, int x, int y) {
  auto value = [&](int c) {
    return frame.depth() == CV_8U ? double(frame.ptr<uchar>(y)[x * frame.channels() + c])
                                  : frame.ptr<ushort>(y)[x * frame.channels() + c] / 257.0;
  };
  if (frame.channels() == 1) return value(0);
  return 0.114 * value(0) + 0.587 * value(1) + 0.299 * value(2);
}

/// One rectangle edge at full resolution: within `search` px of the decimated edge
/// `coarse`, the first line from outside in (step -1 or +1 along the axis) where most of
/// the pixels across the middle of the edge differ from the background.
int refineEdge(const cv::Mat& frame, bool vertical, int coarse, int dir, int from, int to, int search, int bg,
               double tol) {
  const int limit = vertical ? frame.cols : frame.rows;
  const int start = std::clamp(coarse - dir * search, 0, limit - 1),
            stop = std::clamp(coarse + dir * search, 0, limit - 1);
  for (int line = start;; line += dir) {
    int differ = 0, n = 0;
    for (int t = from; t < to; t += 2, ++n)
      if (std::abs((vertical ? greyAt(frame, line, t) : greyAt(frame, t, line)) - bg) > tol) ++differ;
    if (n > 0 && 2 * differ > n) return line;
    if (line == stop) break;
  }
  return coarse;
}

} // namespace

MonitorCrop findFluoroRegion(const cv::Mat& frame, const MonitorCropOptions& o) {
  if (frame.empty()) throw InputError("the monitor frame is empty");
  const int f = std::max(1, o.decimation);
  const std::pair<int, double> border = borderBackground(frame, o.backgroundTolerance);
  if (f == 1 || std::min(frame.cols, frame.rows) < 64 * f) return regionOfGrey(monitorGrey(frame), border, o);
  // The region found on every f-th pixel (a monitor's region is hundreds of pixels wide, its
  // border far wider than f), then its edges placed at full resolution: the morphology and
  // the components cost f^2 less.
  cv::Mat small;
  cv::resize(frame, small, cv::Size(frame.cols / f, frame.rows / f), 0, 0, cv::INTER_NEAREST);
  MonitorCropOptions so = o;
  so.decimation = f;
  // (OpenCV's nearest neighbour takes pixel floor(i * f) for pixel i: coordinates scale by f.)
  MonitorCrop coarse = regionOfGrey(monitorGrey(small), border, so);
  if (!coarse.found || coarse.hasFlag("no_monitor_border")) {
    if (coarse.found) {
      coarse.rect = {0, 0, frame.cols, frame.rows};
      coarse.mask = cv::Mat(frame.size(), CV_8U, cv::Scalar(255));
    }
    return coarse;
  }
  if (coarse.shape == MonitorCrop::Shape::Irregular) return regionOfGrey(monitorGrey(frame), border, o);
  const int bg = coarse.background;
  const double tol = o.backgroundTolerance;
  MonitorCrop crop = coarse;
  if (coarse.shape == MonitorCrop::Shape::Rectangle) {
    const cv::Rect b = coarse.rect;
    const int x0 = b.x * f, y0 = b.y * f, x1 = (b.x + b.width - 1) * f, y1 = (b.y + b.height - 1) * f;
    const int rowsFrom = y0 + (y1 - y0) / 5, rowsTo = y1 - (y1 - y0) / 5;
    const int colsFrom = x0 + (x1 - x0) / 5, colsTo = x1 - (x1 - x0) / 5;
    const int left = refineEdge(frame, true, x0, +1, rowsFrom, rowsTo, 2 * f, bg, tol);
    const int right = refineEdge(frame, true, x1, -1, rowsFrom, rowsTo, 2 * f, bg, tol);
    const int top = refineEdge(frame, false, y0, +1, colsFrom, colsTo, 2 * f, bg, tol);
    const int bottom = refineEdge(frame, false, y1, -1, colsFrom, colsTo, 2 * f, bg, tol);
    crop.rect = cv::Rect(left, top, right - left + 1, bottom - top + 1) & cv::Rect(0, 0, frame.cols, frame.rows);
    // Edges that moved by more than the search allows (a picture whose margin looks like the
    // background): the full-resolution search decides.
    if (crop.rect.width < b.width * f - 4 * f || crop.rect.height < b.height * f - 4 * f)
      return regionOfGrey(monitorGrey(frame), border, o);
    crop.mask = cv::Mat(crop.rect.size(), CV_8U, cv::Scalar(255));
    return crop;
  }
  // A circle: its rim at full resolution along 180 rays from the decimated centre (from
  // outside in, the first of three pixels in a row that differ from the background), a
  // least-squares circle through the rim points.
  const double cx = coarse.circleCentre.x * f, cy = coarse.circleCentre.y * f;
  const double R = coarse.circleRadius * f;
  std::vector<cv::Point2d> rim;
  for (int a = 0; a < 180; ++a) {
    const double th = 2 * CV_PI * a / 180, c = std::cos(th), sn = std::sin(th);
    int run = 0;
    for (double r = R + 3 * f; r > R - 3 * f; r -= 1) {
      const int x = int(std::lround(cx + r * c)), y = int(std::lround(cy + r * sn));
      if (x < 0 || y < 0 || x >= frame.cols || y >= frame.rows) {
        run = 0;
        continue;
      }
      run = std::abs(greyAt(frame, x, y) - bg) > tol ? run + 1 : 0;
      if (run == 3) {
        // The rim: half a pixel beyond the outermost pixel of the run.
        const double rr = r + 2 + 0.5;
        rim.push_back({cx + rr * c, cy + rr * sn});
        break;
      }
    }
  }
  if (rim.size() < 60) return regionOfGrey(monitorGrey(frame), border, o);
  // Kasa's fit: x^2 + y^2 + D x + E y + F = 0, linear in D, E, F.
  cv::Mat A(int(rim.size()), 3, CV_64F), rhs(int(rim.size()), 1, CV_64F), sol;
  for (int i = 0; i < int(rim.size()); ++i) {
    A.at<double>(i, 0) = rim[i].x;
    A.at<double>(i, 1) = rim[i].y;
    A.at<double>(i, 2) = 1;
    rhs.at<double>(i) = -(rim[i].x * rim[i].x + rim[i].y * rim[i].y);
  }
  cv::solve(A, rhs, sol, cv::DECOMP_SVD);
  const double ccx = -0.5 * sol.at<double>(0), ccy = -0.5 * sol.at<double>(1);
  const double rad = std::sqrt(std::max(0.0, ccx * ccx + ccy * ccy - sol.at<double>(2)));
  crop.circleCentre = {ccx, ccy};
  crop.circleRadius = rad;
  const int bx0 = std::max(0, int(std::floor(ccx - rad + 0.5))), by0 = std::max(0, int(std::floor(ccy - rad + 0.5)));
  const int bx1 = std::min(frame.cols, int(std::ceil(ccx + rad + 0.5))),
            by1 = std::min(frame.rows, int(std::ceil(ccy + rad + 0.5)));
  crop.rect = cv::Rect(bx0, by0, bx1 - bx0, by1 - by0);
  crop.mask = cv::Mat::zeros(crop.rect.size(), CV_8U);
  cv::circle(crop.mask, cv::Point2d(ccx - bx0, ccy - by0), std::max(1, static_cast<int>(std::floor(rad - 1))),
             cv::Scalar(255), cv::FILLED, cv::LINE_8);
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
  monitorGrey(frame(crop.rect)).convertTo(out, CV_32F); // only the crop's pixels converted
  return out;
}

} // namespace mtfn
