// mtfn decompose and mtfn condition end to end: a simulated case, and a simulated monitor
// frame showing a simulated fluoroscopy with its SID and angles.
#include "Decomposition/FluoroDecomposition.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/MonitorLayoutIO.h"
#include "Simulation/MonitorFrameSimulator.h"
#include "TestDecompositionSupport.h"
#include "TestSupport.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace mtfn;
using test::runCli;

TEST(DecompositionCLI, DecomposeACaseAndRefuseBadInput) {
  test::TempDir tmp;
  const auto p = runCli("phantom torso --size 92 70 100 --spacing 3.2 3.2 4 -o " + tmp.file("torso.nrrd"));
  ASSERT_EQ(p.exitCode, 0) << p.err;
  const auto s = runCli("simulate --ct " + tmp.file("torso.nrrd") + " --out " + tmp.file("case") +
                        " --width 1017 --height 1017 --pixel-spacing 0.29");
  ASSERT_EQ(s.exitCode, 0) << s.err;
  const auto r = runCli("decompose " + tmp.file("case") + " --out " + tmp.file("out") + " --json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("format"), "mtfn-decomposition/1");
  EXPECT_EQ(j.at("seeds"), "pose");
  EXPECT_EQ(j.at("fiducials").size(), 19u); // all 19 in view (the demo's AP case)
  for (const char* f : {"artifact_free.mha", "residual.mha", "overview.png", "decomposition.json"})
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out") + "/" + f)) << f;
  // The two images add up to the case's line integrals.
  const EvaluationCase c = readCase(tmp.file("case"));
  const cv::Mat a = readImage(tmp.file("out") + "/artifact_free.mha"),
                res = readImage(tmp.file("out") + "/residual.mha");
  EXPECT_LT(cv::norm(a + res - c.fluoroLineIntegral, cv::NORM_INF), 1e-5);

  // Bad input: a missing model, an image without a case, a wrong model output name.
  const auto m =
      runCli("decompose " + tmp.file("case") + " --out " + tmp.file("o2") + " --model " + tmp.file("no.onnx"));
  EXPECT_NE(m.exitCode, 0);
  std::ofstream(tmp.file("junk.onnx")) << "junk";
  const auto k =
      runCli("decompose " + tmp.file("case") + " --out " + tmp.file("o3") + " --model " + tmp.file("junk.onnx"));
  EXPECT_EQ(k.exitCode, 2) << k.err;
  EXPECT_NE(k.err.find("not an ONNX model"), std::string::npos) << k.err;
  const auto n = runCli("decompose " + tmp.file("case") + " --out " + tmp.file("o4") + " --model " +
                        tmp.file("junk.onnx") + " --model-output both");
  EXPECT_EQ(n.exitCode, 2) << n.err;
}

// mtfn register --decompose registers the artifact-free image: the result says so, and its
// registration succeeds against the simulated truth (mtfn evaluate, mPD < 5 mm).
TEST(DecompositionCLI, RegisterTheArtifactFreeImage) {
  test::TempDir tmp;
  ASSERT_EQ(runCli("phantom torso --size 92 70 100 --spacing 3.2 3.2 4 -o " + tmp.file("torso.nrrd")).exitCode, 0);
  const auto s = runCli("simulate --ct " + tmp.file("torso.nrrd") + " --out " + tmp.file("case") +
                        " --width 1017 --height 1017 --pixel-spacing 0.29");
  ASSERT_EQ(s.exitCode, 0) << s.err;
  const auto r = runCli("register " + tmp.file("case") + " --decompose --out " + tmp.file("r.json"));
  ASSERT_TRUE(r.exitCode == 0 || r.exitCode == 4) << r.err;
  EXPECT_NE(r.err.find("artifact-free image"), std::string::npos) << r.err;
  const auto e = runCli("evaluate " + tmp.file("case") + " " + tmp.file("r.json"));
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const auto j = nlohmann::json::parse(e.out);
  EXPECT_TRUE(j.at("success").get<bool>()) << e.out;
  EXPECT_LT(j.at("mPD_mm").get<double>(), 1.0) << e.out;
}

TEST(DecompositionCLI, ConditionAMonitorFrame) {
  test::TempDir tmp;
  CaseScenario s;
  const test::DecompositionView v = test::simulateDecompositionView(s);
  // The monitor's window: line integrals 0..6 to grey 230..30 (attenuation dark); carm.json
  // below states it as the display domain with I0 = 230 (grey = 230 exp(-L) is what a
  // log-free window is not, so the line integrals read back are only monotone in the true
  // ones: enough for crop, OCR, detection and the pose).
  cv::Mat grey;
  v.sim.lineIntegral.convertTo(grey, CV_8U, -200.0 / 6.0, 230.0);
  const MonitorLayout layout =
      readMonitorLayout(std::string(MTFN_SOURCE_DIR) + "/Resources/MonitorLayouts/simulated.json");
  MonitorFrameSpec spec;
  spec.texts = {{"sid", sidOverlayText(1000, true)},
                {"primary", primaryOverlayText(0)},
                {"secondary", secondaryOverlayText(0, false)}};
  const SimulatedMonitorFrame f = simulateMonitorFrame(grey, layout, spec);
  writeColorImage(f.bgr, tmp.file("frame.png"));
  // The C-arm as calibrated for this monitor: spacing per monitor pixel; a stale SID the
  // OCR must replace.
  CArmSpec carm;
  carm.width = f.fluoroRect.width;
  carm.height = f.fluoroRect.height;
  carm.pixelSpacing = Vec2::Constant(0.29 * 1017.0 / f.fluoroRect.width);
  carm.sid = 900;
  carm.intensity = CArmSpec::Intensity::Display;
  carm.i0 = 230;
  writeCArm(carm, tmp.file("carm.json"));
  const auto r = runCli("condition " + tmp.file("frame.png") + " --layout simulated --carm " + tmp.file("carm.json") +
                        " --out " + tmp.file("out") + " --json");
  ASSERT_TRUE(r.exitCode == 0 || r.exitCode == 4) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::cout << "condition: " << j.dump() << "\n";
  EXPECT_EQ(j.at("sid_mm"), 1000.0);
  EXPECT_TRUE(j.at("pose").get<bool>()) << r.err;
  EXPECT_GE(j.at("fiducials_detected").get<int>(), 12);
  for (const char* name : {"fluoro.mha", "artifact_free.mha", "residual.mha", "carm.json", "fiducials.json",
                           "overview.png", "condition.json"})
    EXPECT_TRUE(std::filesystem::exists(tmp.file("out") + "/" + name)) << name;
  EXPECT_DOUBLE_EQ(readCArm(tmp.file("out") + "/carm.json").sid, 1000.0);
  // No fluoroscopic region: a clear failure.
  writeColorImage(cv::Mat(600, 800, CV_8UC3, cv::Scalar(0, 0, 0)), tmp.file("black.png"));
  const auto b = runCli("condition " + tmp.file("black.png") + " --layout simulated --carm " + tmp.file("carm.json") +
                        " --out " + tmp.file("o2"));
  EXPECT_EQ(b.exitCode, 3) << b.err;
  EXPECT_NE(b.err.find("no fluoroscopic region"), std::string::npos) << b.err;
}
