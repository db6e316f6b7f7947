// Display images -> line integrals, and flips, applied once at input.
#include "Case/FluoroDomain.h"
#include "Core/Error.h"

#include <gtest/gtest.h>

using namespace mtfn;

namespace {
CArmSpec spec(int w, int h) {
  CArmSpec c;
  c.width = w;
  c.height = h;
  c.sid = 1000;
  return c;
}
} // namespace

TEST(FluoroDomain, DarkAndBrightDisplayMapToTheSameLineIntegral) {
  cv::Mat I = (cv::Mat_<float>(1, 3) << 1000, 500, 100);
  CArmSpec c = spec(3, 1);
  c.intensity = CArmSpec::Intensity::Display;
  c.i0 = 1000;
  const cv::Mat a = toLineIntegral(I, c);
  EXPECT_NEAR(a.at<float>(0), 0.0, 1e-6);
  EXPECT_NEAR(a.at<float>(1), std::log(2.0), 1e-6);
  EXPECT_NEAR(a.at<float>(2), std::log(10.0), 1e-6);
  c.polarity = CArmSpec::Polarity::AttenuatingBright;
  const cv::Mat b = toLineIntegral(cv::Mat(1000 - I), c);
  EXPECT_LT(cv::norm(a, b, cv::NORM_INF), 1e-5);
  c.i0.reset(); // "max": the image maximum is I0
  c.polarity = CArmSpec::Polarity::AttenuatingDark;
  EXPECT_LT(cv::norm(toLineIntegral(I, c), a, cv::NORM_INF), 1e-6);
  // Zero counts stay finite.
  c.i0 = 1000;
  const cv::Mat z = toLineIntegral(cv::Mat(1, 3, CV_32F, cv::Scalar(0)), c);
  EXPECT_TRUE(cv::checkRange(z));
}

TEST(FluoroDomain, FlipsAreAppliedOnce) {
  cv::Mat I = (cv::Mat_<float>(2, 3) << 1, 2, 3, 4, 5, 6);
  CArmSpec c = spec(3, 2);
  c.flip = CArmSpec::Flip::U;
  EXPECT_EQ(toLineIntegral(I, c).at<float>(0, 0), 3.0f);
  c.flip = CArmSpec::Flip::V;
  EXPECT_EQ(toLineIntegral(I, c).at<float>(0, 0), 4.0f);
  c.flip = CArmSpec::Flip::Rot180;
  EXPECT_EQ(toLineIntegral(I, c).at<float>(0, 0), 6.0f);
  EXPECT_EQ(applyFlip(applyFlip(I, c.flip), c.flip).at<float>(1, 2), 6.0f);
}

TEST(FluoroDomain, RefusesWrongSizeAndNaN) {
  cv::Mat I(4, 5, CV_32F, cv::Scalar(1));
  EXPECT_THROW(toLineIntegral(I, spec(5, 5)), InputError);
  I.at<float>(1, 1) = std::nanf("");
  EXPECT_THROW(toLineIntegral(I, spec(5, 4)), InputError);
}
