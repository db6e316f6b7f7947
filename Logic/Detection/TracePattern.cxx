#include "Detection/TracePattern.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace mtfn {

namespace {

/// The digital segment of length lengthPx at orientation k of n, through the centre of an
/// odd square kernel (OpenCV's erosion runs over the kernel's non-zero points, vectorised
/// along the rows).
cv::Mat segmentKernel(const TracePatternOptions& o, int k) {
  const int half = int(std::ceil(0.5 * o.lengthPx));
  const int side = 2 * half + 1;
  const double a = M_PI * k / o.orientations, c = std::cos(a), s = std::sin(a);
  cv::Mat kernel(side, side, CV_8U, cv::Scalar(0));
  const double r = 0.5 * o.lengthPx;
  cv::line(kernel, cv::Point(int(std::lround(half - r * c)), int(std::lround(half - r * s))),
           cv::Point(int(std::lround(half + r * c)), int(std::lround(half + r * s))), cv::Scalar(1), 1, cv::LINE_8);
  return kernel;
}

void checkOptions(const cv::Mat& image, const TracePatternOptions& o) {
  if (image.empty() || image.type() != CV_32FC1) throw InputError("trace pattern: expected a CV_32F image");
  if (!(o.lengthPx >= 3) || o.orientations < 1)
    throw InputError("trace pattern: need a segment of >= 3 px and >= 1 orientation");
}

} // namespace

cv::Mat linePatternAbove(const cv::Mat& image, const cv::Mat& base, double floor, const TracePatternOptions& o,
                         cv::Mat* orientation) {
  return linePatternAbove(image, base, cv::Mat(image.size(), CV_32F, cv::Scalar(floor)), o, orientation);
}

cv::Mat linePatternAbove(const cv::Mat& image, const cv::Mat& base, const cv::Mat& floor, const TracePatternOptions& o,
                         cv::Mat* orientation) {
  checkOptions(image, o);
  if (floor.size() != image.size() || floor.type() != CV_32FC1)
    throw InputError("trace pattern: the floor must be CV_32F of the image's size");
  if (base.size() != image.size() || base.type() != CV_32FC1)
    throw InputError("trace pattern: the base must be CV_32F of the image's size");
  const int n = o.orientations;
  std::vector<cv::Mat> excess(n);
  for (int k = 0; k < n; ++k) {
    cv::Mat opened;
    cv::morphologyEx(image, opened, cv::MORPH_OPEN, segmentKernel(o, k), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    // A hard threshold: a soft one (less the floor) would leave the floor on every line and
    // twice it at every crossing, a blob.
    excess[k] = opened - base;
    excess[k].setTo(0, excess[k] <= floor);
  }
  cv::Mat sum(image.size(), CV_32F, cv::Scalar(0));
  if (orientation) *orientation = cv::Mat(image.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < image.rows; ++y) {
    std::vector<const float*> e(n);
    for (int k = 0; k < n; ++k) e[k] = excess[k].ptr<float>(y);
    float* out = sum.ptr<float>(y);
    uchar* ori = orientation ? orientation->ptr<uchar>(y) : nullptr;
    for (int x = 0; x < image.cols; ++x) {
      float total = 0, best = 0;
      int arg = 0;
      for (int k = 0; k < n; ++k) {
        const float v = e[k][x];
        if (!(v > 0)) continue;
        // A maximum over the orientations within 30 deg (two steps of 15 deg) either side,
        // ties to the first: a trace through a sphere holds segments tilted from it too, a
        // plateau whose noise must not count it twice.
        bool peak = true;
        for (int j = 1; j <= std::min(2, n / 2) && peak; ++j) {
          const float prev = e[(k + n - j) % n][x], next = e[(k + j) % n][x];
          if (prev > v || next >= v) peak = false;
        }
        if (peak) total += v;
        if (v > best) best = v, arg = k;
      }
      out[x] = total;
      if (ori) ori[x] = uchar(arg);
    }
  }
  return sum;
}

cv::Mat lineOpeningSupremum(const cv::Mat& image, const TracePatternOptions& o, cv::Mat* orientation) {
  checkOptions(image, o);
  cv::Mat sup;
  for (int k = 0; k < o.orientations; ++k) {
    cv::Mat opened;
    cv::morphologyEx(image, opened, cv::MORPH_OPEN, segmentKernel(o, k), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    if (sup.empty()) {
      sup = opened;
      if (orientation) *orientation = cv::Mat(image.size(), CV_8U, cv::Scalar(0));
    } else {
      if (orientation) orientation->setTo(cv::Scalar(k), opened > sup);
      sup = cv::max(sup, opened);
    }
  }
  return sup;
}

} // namespace mtfn
