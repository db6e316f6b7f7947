// The level rule's image side (Geometry/ImageLevels.h) against the level camera and
// block averages written out by hand.
#include "Core/Error.h"
#include "Geometry/CArmCamera.h"
#include "Geometry/ImageLevels.h"

#include <gtest/gtest.h>

using namespace mtfn;

TEST(Levels, ImageSizeIsTheLevelCamerasSize) {
  const CArmCamera cam(1017, 1003, 1000.0, Vec2(0.29, 0.29));
  const cv::Mat full(cam.height(), cam.width(), CV_32F, cv::Scalar(1));
  for (int k : {1, 2, 4, 8}) {
    const cv::Mat level = fixedImageAtLevel(full, k);
    EXPECT_EQ(level.cols, cam.atLevel(k).width()) << "level " << k;
    EXPECT_EQ(level.rows, cam.atLevel(k).height()) << "level " << k;
    EXPECT_EQ(level.type(), CV_32F);
  }
}

TEST(Levels, FixedImageIsTheBlockMeanAsFloat) {
  cv::Mat a(4, 6, CV_16U);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 6; ++c) a.at<unsigned short>(r, c) = static_cast<unsigned short>(100 * r + c);
  const cv::Mat b = fixedImageAtLevel(a, 2);
  ASSERT_EQ(b.size(), cv::Size(3, 2));
  EXPECT_FLOAT_EQ(b.at<float>(1, 2), (204 + 205 + 304 + 305) / 4.0f);
  const cv::Mat same = fixedImageAtLevel(a, 1);
  EXPECT_EQ(same.type(), CV_32F);
  EXPECT_FLOAT_EQ(same.at<float>(3, 5), 305.0f);
  EXPECT_THROW(fixedImageAtLevel(cv::Mat(), 2), InputError);
  EXPECT_THROW(fixedImageAtLevel(cv::Mat(4, 4, CV_8UC3), 2), InputError);
}

TEST(Levels, MaskPixelIsUsedWhenMostOfItsBlockIs) {
  // 2x2 blocks holding 0, 1, 2, 3 and 4 used pixels of four.
  cv::Mat m(2, 10, CV_8U, cv::Scalar(0));
  for (int b = 0; b < 5; ++b)
    for (int i = 0; i < b; ++i) m.at<unsigned char>(i / 2, 2 * b + i % 2) = 7; // any non-zero is used
  const cv::Mat l = maskAtLevel(m, 2);
  ASSERT_EQ(l.size(), cv::Size(5, 1));
  ASSERT_EQ(l.type(), CV_8UC1);
  const int expected[5] = {0, 0, 0, 255, 255};
  for (int b = 0; b < 5; ++b) EXPECT_EQ(int(l.at<unsigned char>(0, b)), expected[b]) << b << " of 4 used";
  EXPECT_TRUE(maskAtLevel(cv::Mat(), 4).empty());
  EXPECT_THROW(maskAtLevel(cv::Mat(4, 4, CV_32F), 2), InputError);
}
