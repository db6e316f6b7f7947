// The conditioning chain in the engine (Conditioning/MonitorConditioning.h): a simulated
// monitor frame showing a simulated fluoroscopy with its SID and angles, conditioned as
// mtfn condition and the live session do it. Oracles: the region the simulator placed the
// picture in, the SID it wrote, the closed form of the grey-to-line-integral map, the
// pose's projections for the fiducials found on the residual.
#include "Conditioning/MonitorConditioning.h"
#include "Core/Error.h"
#include "IO/MonitorLayoutIO.h"
#include "Simulation/MonitorFrameSimulator.h"
#include "TestDecompositionSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iostream>

using namespace mtfn;

namespace {

MonitorLayout simulatedLayout() {
  return readMonitorLayout(std::string(MTFN_SOURCE_DIR) + "/Resources/MonitorLayouts/simulated.json");
}

} // namespace

TEST(DecompositionConditioning, AMonitorFrameCroppedReadAndDecomposed) {
  CaseScenario s;
  const test::DecompositionView v = test::simulateDecompositionView(s);
  // The monitor's window: line integrals 0..6 to grey 230..30, attenuation dark.
  cv::Mat grey;
  v.sim.lineIntegral.convertTo(grey, CV_8U, -200.0 / 6.0, 230.0);
  const MonitorLayout layout = simulatedLayout();
  MonitorFrameSpec spec;
  spec.texts = {{"sid", sidOverlayText(1000, true)},
                {"primary", primaryOverlayText(0)},
                {"secondary", secondaryOverlayText(0, false)}};
  const SimulatedMonitorFrame f = simulateMonitorFrame(grey, layout, spec);
  // carm.json as calibrated for this monitor, with a stale SID the OCR must replace and
  // an image size the crop must replace.
  CArmSpec carm;
  carm.width = 640;
  carm.height = 480;
  carm.pixelSpacing = Vec2::Constant(0.29 * 1017.0 / f.fluoroRect.width);
  carm.sid = 900;
  carm.intensity = CArmSpec::Intensity::Display;
  carm.i0 = 230;
  OverlayReader reader;
  const ConditionedFrame c = conditionMonitorFrame(f.bgr, layout, carm, test::bundledFrame(), reader);
  const MonitorInput& in = c.input;

  EXPECT_NEAR(in.crop.rect.x, f.fluoroRect.x, 1);
  EXPECT_NEAR(in.crop.rect.y, f.fluoroRect.y, 1);
  EXPECT_NEAR(in.crop.rect.width, f.fluoroRect.width, 2);
  EXPECT_NEAR(in.crop.rect.height, f.fluoroRect.height, 2);
  EXPECT_TRUE(in.sidRead);
  EXPECT_DOUBLE_EQ(in.carm.sid, 1000.0);
  EXPECT_EQ(in.carm.width, in.crop.rect.width);
  EXPECT_EQ(in.carm.height, in.crop.rect.height);
  ASSERT_EQ(in.lineIntegral.size(), in.crop.rect.size());
  // The map's closed form at every 37th pixel: L = -ln(max(g, 0.23) / 230), g the
  // monitor's grey there.
  cv::Mat monGrey;
  cv::cvtColor(f.bgr, monGrey, cv::COLOR_BGR2GRAY);
  double worst = 0;
  for (int y = 0; y < in.lineIntegral.rows; y += 37)
    for (int x = 0; x < in.lineIntegral.cols; x += 37) {
      const double g =
          std::min(230.0, std::max(0.23, double(monGrey.at<uchar>(in.crop.rect.y + y, in.crop.rect.x + x))));
      worst = std::max(worst, std::abs(in.lineIntegral.at<float>(y, x) - -std::log(g / 230.0)));
    }
  EXPECT_LT(worst, 1e-5);

  ASSERT_TRUE(c.pose.has_value());
  EXPECT_GE(c.pose->fiducialIds.size(), 12u);
  // The parts add up to the input exactly; every fiducial on the residual lies where the
  // pose projects a fiducial, within a quarter of its diameter (as the pose tests count a
  // detection true).
  const FluoroDecomposition& d = c.decomposition;
  EXPECT_LT(cv::norm(d.artifactFree + d.residual - in.lineIntegral, cv::NORM_INF), 1e-5);
  EXPECT_GE(c.fiducials.size(), 12u);
  const std::vector<FiducialDetection> predicted =
      predictedFiducials(test::bundledFrame(), in.carm.camera(), c.pose->FGToSource);
  double worstOff = 0;
  for (const FiducialDetection& det : c.fiducials) {
    double best = 1e9, d4 = 0;
    for (const FiducialDetection& p : predicted)
      if ((p.uv - det.uv).norm() < best) best = (p.uv - det.uv).norm(), d4 = 0.25 * p.diameterPx;
    EXPECT_LT(best, d4) << "a fiducial on the residual at " << det.uv.transpose() << " away from the pose's";
    worstOff = std::max(worstOff, best);
  }
  std::cout << c.fiducials.size() << " fiducials on the residual, worst " << worstOff
            << " px from the pose's projections\n";
  std::vector<std::string> steps;
  for (const StepTime& t : c.timing) steps.push_back(t.step);
  EXPECT_EQ(steps,
            (std::vector<std::string>{"crop", "ocr", "line integral", "pose", "decomposition", "detect on residual"}));
}

TEST(DecompositionConditioning, WithoutALayoutTheWholeFrameInLineIntegrals) {
  cv::Mat g(60, 80, CV_8U);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x) g.at<uchar>(y, x) = uchar((3 * x + 5 * y) % 256);
  CArmSpec carm;
  carm.width = 80;
  carm.height = 60;
  carm.sid = 1000;
  carm.pixelSpacing = Vec2::Constant(0.3);
  // Attenuation bright, I0 200, gamma 2: L = -ln(clamp(200 - g, 0.2, 200) / 200) / 2.
  MonitorIntensity m;
  m.i0 = 200;
  m.gamma = 2;
  m.attenuatingBright = true;
  const MonitorInput in = readMonitorInput(g, nullptr, carm, m, nullptr);
  EXPECT_EQ(in.crop.rect, cv::Rect(0, 0, 80, 60));
  EXPECT_FALSE(in.sidRead);
  ASSERT_EQ(in.lineIntegral.size(), g.size());
  double worst = 0;
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x) {
      const double I = std::clamp(200.0 - g.at<uchar>(y, x), 0.2, 200.0);
      worst = std::max(worst, std::abs(in.lineIntegral.at<float>(y, x) - -std::log(I / 200.0) / 2));
    }
  EXPECT_LT(worst, 1e-5);
  // carm.json's display domain gives the mapping; a line-integral carm.json, I0 = 255.
  carm.intensity = CArmSpec::Intensity::Display;
  carm.polarity = CArmSpec::Polarity::AttenuatingBright;
  carm.i0 = 180;
  EXPECT_TRUE(monitorIntensityFor(carm).attenuatingBright);
  EXPECT_DOUBLE_EQ(*monitorIntensityFor(carm).i0, 180);
  carm.intensity = CArmSpec::Intensity::LineIntegral;
  EXPECT_DOUBLE_EQ(*monitorIntensityFor(carm).i0, 255);
  EXPECT_FALSE(monitorIntensityFor(carm).attenuatingBright);
  // A frame with no fluoroscopic region: refused, naming why.
  const MonitorLayout layout = simulatedLayout();
  try {
    readMonitorInput(cv::Mat(600, 800, CV_8UC3, cv::Scalar(0, 0, 0)), &layout, carm, m, nullptr);
    ADD_FAILURE() << "a black frame was conditioned";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("no fluoroscopic region"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("black_frame"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readMonitorInput(cv::Mat(), nullptr, carm, m, nullptr), InputError);
}
