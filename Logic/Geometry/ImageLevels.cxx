#include "Geometry/ImageLevels.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

namespace mtfn {

cv::Mat downsampleLevel(const cv::Mat& image, int k) {
  if (k <= 1) return image.clone();
  const cv::Mat crop = image(cv::Rect(0, 0, (image.cols / k) * k, (image.rows / k) * k));
  cv::Mat out;
  cv::resize(crop, out, cv::Size(image.cols / k, image.rows / k), 0, 0, cv::INTER_AREA); // exact block mean
  return out;
}

cv::Mat fixedImageAtLevel(const cv::Mat& fullResolution, int level) {
  if (fullResolution.empty() || fullResolution.channels() != 1)
    throw InputError("registration: the fixed image must be a non-empty single-channel image");
  cv::Mat f;
  fullResolution.convertTo(f, CV_32F);
  return level == 1 ? f : downsampleLevel(f, level);
}

cv::Mat maskAtLevel(const cv::Mat& mask, int level) {
  if (mask.empty()) return cv::Mat();
  if (mask.type() != CV_8UC1) throw InputError("registration: the mask must be CV_8UC1");
  cv::Mat used = mask != 0, f; // 255 where used
  used.convertTo(f, CV_32F, 1.0 / 255.0);
  // a level pixel is used when most of its block is
  const cv::Mat out = downsampleLevel(f, level) > 0.5;
  return out;
}

} // namespace mtfn
