// The display windowing (Case/DisplayWindow.h) on a ramp whose percentiles are known.
#include "Case/DisplayWindow.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace mtfn;

TEST(DisplayWindow, RampMapsItsPercentilesToWhiteAndBlack) {
  // 10000 values 0..9999 in shuffled-looking order: the 1st percentile is 100, the 99th 9900.
  cv::Mat L(100, 100, CV_32F);
  for (int i = 0; i < 10000; ++i) L.at<float>(i % 100, i / 100) = float((i * 7919) % 10000);
  const cv::Mat g = windowForDisplay(L);
  ASSERT_EQ(g.type(), CV_8U);
  ASSERT_EQ(g.size(), L.size());
  for (int r = 0; r < L.rows; ++r)
    for (int c = 0; c < L.cols; ++c) {
      const double x = L.at<float>(r, c), expected = std::clamp((9900 - x) * 255.0 / 9800.0, 0.0, 255.0);
      EXPECT_NEAR(g.at<unsigned char>(r, c), expected, 0.5 + 1e-3) << "value " << x; // dark = attenuating
    }
}

TEST(DisplayWindow, AnyDepthGivesTheFloatImagesWindow) {
  cv::Mat f(20, 30, CV_32F), u(20, 30, CV_16U);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 30; ++c) {
      u.at<unsigned short>(r, c) = static_cast<unsigned short>((37 * r + 11 * c) % 500);
      f.at<float>(r, c) = float(u.at<unsigned short>(r, c));
    }
  const cv::Mat g16 = windowForDisplay(u);
  ASSERT_EQ(g16.type(), CV_8U);
  EXPECT_EQ(cv::norm(g16, windowForDisplay(f), cv::NORM_INF), 0.0);
}
