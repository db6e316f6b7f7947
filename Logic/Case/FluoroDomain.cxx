#include "Case/FluoroDomain.h"

#include "Core/Error.h"

#include <opencv2/core.hpp>

#include <cmath>

namespace mtfn {

cv::Mat applyFlip(const cv::Mat& image, CArmSpec::Flip flip) {
  cv::Mat out;
  switch (flip) {
    case CArmSpec::Flip::None: return image.clone();
    case CArmSpec::Flip::U: cv::flip(image, out, 1); return out;
    case CArmSpec::Flip::V: cv::flip(image, out, 0); return out;
    case CArmSpec::Flip::Rot180: cv::flip(image, out, -1); return out;
  }
  return image.clone();
}

cv::Mat toLineIntegral(const cv::Mat& stored, const CArmSpec& carm, const std::string& what) {
  if (stored.empty() || stored.channels() != 1) throw InputError(what + ": expected a single-channel image");
  if (stored.cols != carm.width || stored.rows != carm.height)
    throw InputError(what + ": image is " + std::to_string(stored.cols) + "x" + std::to_string(stored.rows) +
                     " px but carm.json's image_size is " + std::to_string(carm.width) + "x" +
                     std::to_string(carm.height));
  cv::Mat f;
  stored.convertTo(f, CV_32F);
  f = applyFlip(f, carm.flip);
  if (cv::checkRange(f) == false) throw InputError(what + ": holds NaN or infinite values");
  if (carm.intensity == CArmSpec::Intensity::LineIntegral) return f;

  double maxv = 0;
  cv::minMaxLoc(f, nullptr, &maxv);
  const double i0 = carm.i0 ? *carm.i0 : maxv;
  if (!(i0 > 0)) throw InputError(what + ": I0 is not positive (an all-black image with i0 \"max\"?)");
  cv::Mat I = carm.polarity == CArmSpec::Polarity::AttenuatingDark ? f : cv::Mat(i0 - f);
  cv::Mat L;
  const double floor = std::min(0.5, 1e-3 * i0);
  cv::max(I, floor, I);
  cv::min(I, i0, I);
  cv::log(I / i0, L);
  return -L;
}

} // namespace mtfn
