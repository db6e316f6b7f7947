// Monitor-pixel spacing calibration (Logic/Monitor/MonitorSpacingCalibration.h) on simulated
// monitor frames. Oracle: the detector spacing of the rendered frame image times the scale
// at which the monitor simulator drew it into its fluoroscopic rectangle (per axis, so an
// unequal scaling is caught too).
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/MonitorCrop.h"
#include "Monitor/MonitorSpacingCalibration.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FrameProjector.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <opencv2/imgproc.hpp>

namespace {

using namespace mtfn;

const FrameDefinition& mountingFrame() {
  static const FrameDefinition f = readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json");
  return f;
}

constexpr double kI0 = 230; // the monitor's grey level of unattenuated X-rays

/// The monitor picture (display grey, attenuating dark) of the frame's detector image.
cv::Mat displayPicture(const CArmCamera& detector) {
  const Mat4 T = makeCasePoses(CaseScenario{}, Vec3::Zero()).FGToSource;
  const cv::Mat L = frameLineIntegral(mountingFrame(), detector, T);
  cv::Mat I;
  cv::exp(-L, I);
  return I * kI0;
}

/// The grabbed picture back as a line integral, -ln(I / I0).
cv::Mat lineIntegralOf(const cv::Mat& grey32) {
  cv::Mat I = cv::max(grey32, 0.5) / kI0, L;
  cv::log(I, L);
  return -L;
}

TEST(MonitorSpacing, RecoversTheMonitorScaleFromTheFiducials) {
  const CArmCamera detector(700, 700, 1000.0, Vec2(0.4, 0.4));
  const cv::Mat picture = displayPicture(detector);
  const MonitorLayout layout = readMonitorLayout(MTFN_SOURCE_DIR "/Resources/MonitorLayouts/simulated.json");
  // Square scaling, then a monitor that stretches the picture unequally.
  for (const cv::Rect& rect : {cv::Rect(38, 76, 870, 870), cv::Rect(40, 120, 860, 760)}) {
    MonitorFrameSpec s;
    s.fluoroRect = rect;
    s.texts = {{"sid", "SID 100 cm"}};
    s.noiseSigma = 1;
    const SimulatedMonitorFrame f = simulateMonitorFrame(picture, layout, s);
    const MonitorCrop crop = findFluoroRegion(f.bgr);
    ASSERT_TRUE(crop.found);
    ASSERT_EQ(crop.rect, f.fluoroRect);
    const cv::Mat L = lineIntegralOf(croppedFluoro(f.bgr, crop));
    const MonitorSpacingCalibration c = calibrateMonitorPixelSpacing(L, 1000.0, mountingFrame());
    const Vec2 truth(0.4 * 700 / rect.width, 0.4 * 700 / rect.height);
    EXPECT_NEAR(c.pixelSpacing.x() / truth.x(), 1.0, 0.01) << c.pixelSpacing.transpose() << " vs " << truth.transpose();
    EXPECT_NEAR(c.pixelSpacing.y() / truth.y(), 1.0, 0.01) << c.pixelSpacing.transpose() << " vs " << truth.transpose();
    EXPECT_GE(c.fiducials, 12);
    EXPECT_LT(c.dltRmsPx, 1.0);
    EXPECT_LT(c.relativeSd, 0.05);
    // carm.json of the picture: written and read back unchanged.
    test::TempDir tmp;
    writeCArm(monitorCArm(c, L.size(), 1000.0), tmp.file("carm.json"));
    const CArmSpec back = readCArm(tmp.file("carm.json"));
    EXPECT_EQ(back.width, rect.width);
    EXPECT_EQ(back.height, rect.height);
    EXPECT_NEAR(back.pixelSpacing.x(), c.pixelSpacing.x(), 1e-9);
    EXPECT_NEAR(back.pixelSpacing.y(), c.pixelSpacing.y(), 1e-9);
    EXPECT_EQ(back.intensity, CArmSpec::Intensity::Display);
  }
}

TEST(MonitorSpacing, BadInput) {
  const cv::Mat L = lineIntegralOf(displayPicture(CArmCamera(400, 400, 1000.0, Vec2(0.7, 0.7))));
  EXPECT_THROW(calibrateMonitorPixelSpacing(L, 0, mountingFrame()), InputError);
  EXPECT_THROW(calibrateMonitorPixelSpacing(cv::Mat(), 1000, mountingFrame()), InputError);
  // No fiducials in the picture: no DLT, a ProcessingError saying why.
  EXPECT_THROW(calibrateMonitorPixelSpacing(cv::Mat(400, 400, CV_32F, cv::Scalar(0.1)), 1000, mountingFrame()),
               ProcessingError);
}

} // namespace
