// The fluoroscopic region of a monitor frame (Logic/Monitor/MonitorCrop.h). Oracle: the
// region the simulator (Logic/Simulation/MonitorFrameSimulator.h) placed the picture in,
// rectangular and circular (image intensifier), at the three usual monitor sizes, light
// and dark, with overlay text around it; and the bad frames, each flagged or refused.
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/MonitorCrop.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <opencv2/imgproc.hpp>

namespace {

using namespace mtfn;

MonitorLayout simulatedLayout() {
  return readMonitorLayout(std::string(MTFN_SOURCE_DIR) + "/Resources/MonitorLayouts/simulated.json");
}

SimulatedMonitorFrame render(cv::Size size, bool circle, bool dark, double scale = 1, int jpeg = 0) {
  MonitorFrameSpec s;
  s.width = size.width;
  s.height = size.height;
  s.circularField = circle;
  s.darkTheme = dark;
  s.textPx = 22;
  s.scale = scale;
  s.jpegQuality = jpeg;
  s.noiseSigma = 2;
  s.texts = {{"sid", "SID 100 cm"}, {"primary", "LAO 30\xC2\xB0"}, {"secondary", "CAU 12\xC2\xB0"}, {"kv", "72 kV"}};
  s.decorations = {{{0.03, 0.005, 0.3, 0.06}, "DOE^JOHN 1961"}, {{0.72, 0.9, 0.2, 0.05}, "10:24:13"}};
  return simulateMonitorFrame(syntheticFluoroPicture({600, 600}, 3), simulatedLayout(), s);
}

struct CropCase {
  cv::Size size;
  bool circle, dark;
};
// Printed, not dumped as bytes: gtest's default shows the struct's padding, which differs
// between runs (and so did the ctest names).
void PrintTo(const CropCase& c, std::ostream* os) {
  *os << c.size.width << "x" << c.size.height << (c.circle ? " circle" : " rectangle") << (c.dark ? " dark" : " light");
}

class MonitorCropSizes : public ::testing::TestWithParam<CropCase> {};

TEST_P(MonitorCropSizes, FindsTheSimulatedRegion) {
  const CropCase c = GetParam();
  const SimulatedMonitorFrame f = render(c.size, c.circle, c.dark, 1, 85);
  const MonitorCrop crop = findFluoroRegion(f.bgr);
  ASSERT_TRUE(crop.found);
  if (!c.circle) {
    EXPECT_EQ(crop.shape, MonitorCrop::Shape::Rectangle);
    EXPECT_NEAR(crop.rect.x, f.fluoroRect.x, 1);
    EXPECT_NEAR(crop.rect.y, f.fluoroRect.y, 1);
    EXPECT_NEAR(crop.rect.width, f.fluoroRect.width, 2);
    EXPECT_NEAR(crop.rect.height, f.fluoroRect.height, 2);
    EXPECT_FALSE(crop.hasFlag("distortion_uncorrected"));
    EXPECT_EQ(cv::countNonZero(crop.mask), crop.rect.area());
  } else {
    EXPECT_EQ(crop.shape, MonitorCrop::Shape::Circle);
    EXPECT_TRUE(crop.hasFlag("distortion_uncorrected"));
    EXPECT_NEAR(crop.circleCentre.x, f.circleCentre.x, 1.0);
    EXPECT_NEAR(crop.circleCentre.y, f.circleCentre.y, 1.0);
    EXPECT_NEAR(crop.circleRadius, f.circleRadius, 1.5);
    // The mask is the disc: its area within 1.5 % of pi r^2, and 0 in the corners.
    EXPECT_NEAR(cv::countNonZero(crop.mask), CV_PI * f.circleRadius * f.circleRadius,
                0.015 * CV_PI * f.circleRadius * f.circleRadius);
    EXPECT_EQ(crop.mask.at<uchar>(0, 0), 0);
    EXPECT_EQ(crop.mask.at<uchar>(crop.mask.rows / 2, crop.mask.cols / 2), 255);
  }
  EXPECT_EQ(crop.mask.size(), crop.rect.size());
}

INSTANTIATE_TEST_SUITE_P(Monitors, MonitorCropSizes,
                         ::testing::Values(CropCase{{1280, 1024}, false, true}, CropCase{{1920, 1080}, false, false},
                                           CropCase{{1920, 1200}, false, true}, CropCase{{1280, 1024}, true, true},
                                           CropCase{{1920, 1080}, true, true}, CropCase{{1920, 1200}, true, false}),
                         [](const ::testing::TestParamInfo<CropCase>& i) {
                           return std::to_string(i.param.size.width) + "x" + std::to_string(i.param.size.height) +
                                  (i.param.circle ? "_circle" : "_rectangle") + (i.param.dark ? "_dark" : "_light");
                         });

TEST(MonitorCrop, ScaledScreenshot) {
  const SimulatedMonitorFrame f = render({1920, 1080}, false, true, 0.5, 80);
  const MonitorCrop crop = findFluoroRegion(f.bgr);
  ASSERT_TRUE(crop.found);
  EXPECT_NEAR(crop.rect.x, f.fluoroRect.x, 1);
  EXPECT_NEAR(crop.rect.width, f.fluoroRect.width, 2);
}

TEST(MonitorCrop, ConfiguredRectangle) {
  const MonitorCrop c = cropFromRectangle({1280, 1024}, {10, 20, 800, 700});
  EXPECT_TRUE(c.found);
  EXPECT_TRUE(c.hasFlag("configured"));
  EXPECT_EQ(cv::countNonZero(c.mask), 800 * 700);
  EXPECT_THROW(cropFromRectangle({1280, 1024}, {600, 20, 800, 700}), InputError);
  MonitorLayout l = simulatedLayout();
  l.fluoroRegion = NormalizedRect{0.25, 0.25, 0.5, 0.5};
  const MonitorCrop lc = cropForLayout(cv::Mat(1024, 1280, CV_8UC3, cv::Scalar(0)), l);
  EXPECT_EQ(lc.rect, cv::Rect(320, 256, 640, 512));
}

TEST(MonitorCrop, BadFramesAreFlagged) {
  EXPECT_THROW(findFluoroRegion(cv::Mat()), InputError);
  EXPECT_THROW(findFluoroRegion(cv::Mat(100, 100, CV_32F, cv::Scalar(0))), InputError);
  const MonitorCrop black = findFluoroRegion(cv::Mat(1024, 1280, CV_8UC3, cv::Scalar(0, 0, 0)));
  EXPECT_FALSE(black.found);
  EXPECT_TRUE(black.hasFlag("no_fluoro_region"));
  EXPECT_TRUE(black.hasFlag("black_frame"));
  const MonitorCrop white = findFluoroRegion(cv::Mat(1024, 1280, CV_8U, cv::Scalar(255)));
  EXPECT_TRUE(white.hasFlag("saturated_frame"));
  EXPECT_FALSE(white.found);
  // A monitor with text only (no fluoroscopic picture).
  MonitorFrameSpec s;
  s.texts = {{"sid", "SID 100 cm"}, {"primary", "LAO 30"}};
  s.textPx = 28;
  cv::Mat frame = simulateMonitorFrame(cv::Mat(10, 10, CV_8U, cv::Scalar(12)), simulatedLayout(), s).bgr;
  const MonitorCrop none = findFluoroRegion(frame);
  EXPECT_FALSE(none.found);
  EXPECT_TRUE(none.hasFlag("no_fluoro_region"));
  EXPECT_THROW(croppedFluoro(frame, none), InputError);
}

TEST(MonitorCrop, FrameWithoutMonitorBorderIsTheImage) {
  const cv::Mat pic = syntheticFluoroPicture({900, 700}, 5);
  const MonitorCrop c = findFluoroRegion(pic);
  ASSERT_TRUE(c.found);
  EXPECT_TRUE(c.hasFlag("no_monitor_border"));
  EXPECT_EQ(c.rect, cv::Rect(0, 0, 900, 700));
  const cv::Mat cropped = croppedFluoro(pic, c);
  EXPECT_EQ(cropped.type(), CV_32F);
  EXPECT_FLOAT_EQ(cropped.at<float>(10, 20), pic.at<uchar>(10, 20));
}

} // namespace
