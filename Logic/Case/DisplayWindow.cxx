#include "Case/DisplayWindow.h"

#include <algorithm>
#include <vector>

namespace mtfn {

cv::Mat windowForDisplay(const cv::Mat& lineIntegral) {
  cv::Mat f;
  lineIntegral.convertTo(f, CV_32F);
  std::vector<float> v(f.begin<float>(), f.end<float>());
  std::nth_element(v.begin(), v.begin() + v.size() / 100, v.end());
  const float lo = v[v.size() / 100];
  std::nth_element(v.begin(), v.begin() + v.size() * 99 / 100, v.end());
  const float hi = v[v.size() * 99 / 100];
  cv::Mat grey;
  cv::Mat((hi - f) * (255.0 / std::max(1e-6f, hi - lo))).convertTo(grey, CV_8U);
  return grey;
}

} // namespace mtfn
