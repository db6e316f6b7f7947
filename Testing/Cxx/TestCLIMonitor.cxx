// mtfn read-monitor and mtfn carm-from-dicom end to end (Docs/Monitor.md). Oracles: the values
// the monitor simulator drew into the frame file; the tags stored in the real X-ray files in
// ../shared/data/xray (skipped when absent), as in TestIODicomXRay.cxx; exit codes 0, 2, 4.
#include "TestSupport.h"

#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/MonitorLayoutIO.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FrameProjector.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include <fstream>

namespace {

using namespace mtfn;
using test::runCli;

const std::string kLayouts = std::string(MTFN_SOURCE_DIR) + "/Resources/MonitorLayouts/";

/// A simulated monitor frame written as PNG; `texts` per field of the simulated layout.
std::string writeFrame(const test::TempDir& tmp, const std::string& name,
                       const std::map<std::string, std::string>& texts, int px = 22) {
  MonitorFrameSpec s;
  s.textPx = px;
  s.texts = texts;
  s.decorations = {{{0.03, 0.005, 0.3, 0.06}, "DOE^JANE 1958"}};
  const SimulatedMonitorFrame f =
      simulateMonitorFrame(syntheticFluoroPicture({600, 600}, 3), readMonitorLayout(kLayouts + "simulated.json"), s);
  const std::string path = tmp.file(name);
  writeColorImage(f.bgr, path);
  return path;
}

nlohmann::json parseJson(const std::string& out) {
  try {
    return nlohmann::json::parse(out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not JSON: " << e.what() << "\n" << out;
    return {};
  }
}

const nlohmann::json* fieldNamed(const nlohmann::json& j, const std::string& name) {
  for (const nlohmann::json& f : j["fields"])
    if (f["name"] == name) return &f;
  return nullptr;
}

TEST(CLIMonitor, ReadMonitorWithALayout) {
  test::TempDir tmp;
  const std::string frame = writeFrame(
      tmp, "m.png",
      {{"sid", "SID 105 cm"}, {"primary", "RAO 32\xC2\xB0"}, {"secondary", "CRA 12\xC2\xB0"}, {"kv", "81 kV"}});
  const auto r = runCli("read-monitor " + frame + " --layout simulated --json");
  ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
  const nlohmann::json j = parseJson(r.out);
  EXPECT_DOUBLE_EQ(j["sid_mm"].get<double>(), 1050);
  EXPECT_DOUBLE_EQ(j["primary_deg"].get<double>(), -32);
  EXPECT_DOUBLE_EQ(j["secondary_deg"].get<double>(), 12);
  EXPECT_TRUE(j["zoom_mm"].is_null()); // the zoom field is empty on this monitor
  const nlohmann::json* sid = fieldNamed(j, "sid");
  ASSERT_NE(sid, nullptr);
  EXPECT_TRUE((*sid)["valid"].get<bool>());
  EXPECT_NE((*sid)["raw_text"].get<std::string>().find("105"), std::string::npos);
  EXPECT_EQ((*sid)["region"].size(), 4u);
  EXPECT_TRUE(j["fluoro_region"]["found"].get<bool>());
  // The text form carries the same values.
  const auto t = runCli("read-monitor " + frame + " --layout " + kLayouts + "simulated.json");
  ASSERT_EQ(t.exitCode, 0) << t.err;
  EXPECT_NE(t.out.find("sid_mm: 1050"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("primary_deg: -32"), std::string::npos) << t.out;
}

TEST(CLIMonitor, ReadMonitorFlagsAMissingFieldWithExitCode4) {
  test::TempDir tmp;
  const std::string frame =
      writeFrame(tmp, "nosid.png", {{"primary", "LAO 8\xC2\xB0"}, {"secondary", "CAU 20\xC2\xB0"}});
  const auto r = runCli("read-monitor " + frame + " --layout simulated --json");
  EXPECT_EQ(r.exitCode, 4) << r.err;
  const nlohmann::json j = parseJson(r.out);
  EXPECT_TRUE(j["sid_mm"].is_null());
  EXPECT_DOUBLE_EQ(j["primary_deg"].get<double>(), 8);
  EXPECT_DOUBLE_EQ(j["secondary_deg"].get<double>(), -20);
  const auto flags = j["flags"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(flags.begin(), flags.end(), "sid:absent"), flags.end()) << r.out;
}

TEST(CLIMonitor, ReadMonitorBadInputExitsWith2) {
  test::TempDir tmp;
  const auto missing = runCli("read-monitor " + tmp.file("none.png") + " --layout simulated");
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_NE(missing.err.find("none.png"), std::string::npos) << missing.err;
  // A layout whose SID region leaves the frame: the error names the field.
  const std::string frame = writeFrame(tmp, "m.png", {{"sid", "SID 100 cm"}});
  {
    std::ofstream l(tmp.file("outside.json"));
    l << R"({"format": "mtfn-monitor-layout/1", "name": "outside", "fields": [
           {"name": "sid", "kind": "sid", "region": [0.9, 0.1, 0.2, 0.05], "unit": "cm"}]})";
  }
  const auto outside = runCli("read-monitor " + frame + " --layout " + tmp.file("outside.json"));
  EXPECT_EQ(outside.exitCode, 2);
  EXPECT_NE(outside.err.find("sid"), std::string::npos) << outside.err;
  {
    std::ofstream l(tmp.file("broken.json"));
    l << R"({"format": "mtfn-monitor-layout/1", "fields": [)";
  }
  const auto broken = runCli("read-monitor " + frame + " --layout " + tmp.file("broken.json"));
  EXPECT_EQ(broken.exitCode, 2);
  EXPECT_NE(broken.err.find("broken.json"), std::string::npos) << broken.err;
}

TEST(CLIMonitor, ReadMonitorFindsAndWritesALayoutThatReadsTheSameAgain) {
  test::TempDir tmp;
  const std::string frame = writeFrame(
      tmp, "m.png", {{"sid", "SID 110 cm"}, {"primary", "LAO 42\xC2\xB0"}, {"secondary", "KRA 7\xC2\xB0"}}, 24);
  const std::string layout = tmp.file("found.json");
  const auto found = runCli("read-monitor " + frame + " --json --write-layout " + layout);
  ASSERT_TRUE(found.exitCode == 0 || found.exitCode == 4) << found.err;
  const nlohmann::json a = parseJson(found.out);
  EXPECT_TRUE(a.contains("layout_search"));
  EXPECT_DOUBLE_EQ(a["primary_deg"].get<double>(), 42);
  EXPECT_DOUBLE_EQ(a["secondary_deg"].get<double>(), 7);
  const MonitorLayout written = readMonitorLayout(layout);
  ASSERT_NE(written.field("primary"), nullptr);
  ASSERT_NE(written.field("secondary"), nullptr);
  // Read again with the layout written: the same fields, regions and values.
  const auto again = runCli("read-monitor " + frame + " --json --layout " + layout);
  EXPECT_EQ(again.exitCode, found.exitCode) << again.err;
  const nlohmann::json b = parseJson(again.out);
  EXPECT_FALSE(b.contains("layout_search"));
  for (const char* k : {"sid_mm", "primary_deg", "secondary_deg"}) EXPECT_EQ(a[k], b[k]) << k;
  ASSERT_EQ(a["fields"].size(), b["fields"].size());
  for (size_t i = 0; i < a["fields"].size(); ++i) EXPECT_EQ(a["fields"][i]["region"], b["fields"][i]["region"]);
  if (!a["sid_mm"].is_null()) { EXPECT_DOUBLE_EQ(a["sid_mm"].get<double>(), 1100); }
}

TEST(CLIMonitor, CarmFromDicomWritesTheStoredGeometry) {
  MTFN_REQUIRE_SHARED(path, "xray/vukicevic_phantom_IM5.dcm");
  test::TempDir tmp;
  const auto r = runCli("carm-from-dicom " + path + " --frame 3 --out " + tmp.file("carm.json") + " --image " +
                        tmp.file("f3.png") + " --json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = parseJson(r.out);
  EXPECT_DOUBLE_EQ(j["sid_mm"].get<double>(), 931);
  EXPECT_EQ(j["frames"].get<int>(), 16);
  EXPECT_EQ(j["transfer_syntax"].get<std::string>(), "1.2.840.10008.1.2.4.70"); // JPEG Lossless, first-order prediction
  const CArmSpec c = readCArm(tmp.file("carm.json"));
  EXPECT_DOUBLE_EQ(c.sid, 931);
  EXPECT_DOUBLE_EQ(c.pixelSpacing.x(), 0.390625);
  EXPECT_EQ(c.width, 512);
  const cv::Mat image = readImage(tmp.file("f3.png"));
  EXPECT_EQ(image.cols, 512);
  EXPECT_EQ(image.rows, 512);
  // GDCM's warnings do not reach the tool's standard error.
  EXPECT_EQ(r.err.find("Warning"), std::string::npos) << r.err;
}

TEST(CLIMonitor, CarmFromDicomNamesAMissingTagAndExitsWith2) {
  MTFN_REQUIRE_SHARED(path, "xray/vukicevic_phantom_IM1.dcm");
  test::TempDir tmp;
  const auto r = runCli("carm-from-dicom " + path + " --out " + tmp.file("carm.json"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("0018,1164"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("carm.json")));
  const auto given = runCli("carm-from-dicom " + path + " --pixel-spacing 0.3 --out " + tmp.file("carm.json"));
  ASSERT_EQ(given.exitCode, 0) << given.err;
  EXPECT_DOUBLE_EQ(readCArm(tmp.file("carm.json")).pixelSpacing.x(), 0.3);
  // Not a DICOM file at all.
  {
    std::ofstream f(tmp.file("x.dcm"));
    f << "not dicom";
  }
  const auto bad = runCli("carm-from-dicom " + tmp.file("x.dcm") + " --out " + tmp.file("c2.json"));
  EXPECT_EQ(bad.exitCode, 2);
  EXPECT_NE(bad.err.find("x.dcm"), std::string::npos) << bad.err;
}

// Oracle: the detector spacing of the rendered frame image times the simulator's scale into
// the monitor's fluoroscopic rectangle (as in TestMonitorSpacing.cxx).
TEST(CLIMonitor, CalibrateMonitorWritesTheSpacingToCarmJson) {
  test::TempDir tmp;
  const FrameDefinition def = readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json");
  const CArmCamera detector(700, 700, 1000.0, Vec2(0.4, 0.4));
  cv::Mat I;
  cv::exp(-frameLineIntegral(def, detector, makeCasePoses(CaseScenario{}, Vec3::Zero()).FGToSource), I);
  MonitorFrameSpec s;
  s.fluoroRect = cv::Rect(38, 76, 870, 870);
  s.texts = {{"sid", "SID 100 cm"}, {"primary", "LAO 0\xC2\xB0"}, {"secondary", "CRA 0\xC2\xB0"}};
  const SimulatedMonitorFrame f = simulateMonitorFrame(I * 230, readMonitorLayout(kLayouts + "simulated.json"), s);
  const std::string frame = tmp.file("fiducials.png");
  writeColorImage(f.bgr, frame);
  const double truth = 0.4 * 700 / 870;
  // The SID given, then read from the frame with the layout.
  for (const std::string& sid : {std::string("--sid 1000"), std::string("--layout simulated")}) {
    const auto r = runCli("calibrate-monitor " + frame + " " + sid + " --out " + tmp.file("carm.json") + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const CArmSpec c = readCArm(tmp.file("carm.json"));
    EXPECT_EQ(c.width, 870);
    EXPECT_DOUBLE_EQ(c.sid, 1000);
    EXPECT_NEAR(c.pixelSpacing.x() / truth, 1.0, 0.01) << sid;
    EXPECT_NEAR(c.pixelSpacing.y() / truth, 1.0, 0.01) << sid;
    EXPECT_EQ(parseJson(r.out)["fiducials"].get<int>() >= 12, true) << r.out;
  }
  // No SID at all; a frame without fiducials.
  EXPECT_EQ(runCli("calibrate-monitor " + frame + " --out " + tmp.file("c.json")).exitCode, 2);
  cv::Mat ramp(600, 600, CV_32F);
  for (int r = 0; r < ramp.rows; ++r) ramp.row(r).setTo(120 + 0.15 * r);
  MonitorFrameSpec p;
  p.texts = {{"sid", "SID 100 cm"}};
  const std::string plain = tmp.file("plain.png");
  writeColorImage(simulateMonitorFrame(ramp, readMonitorLayout(kLayouts + "simulated.json"), p).bgr, plain);
  const auto none = runCli("calibrate-monitor " + plain + " --sid 1000 --out " + tmp.file("c.json"));
  EXPECT_EQ(none.exitCode, 3) << none.err;
  EXPECT_NE(none.err.find("fiducials"), std::string::npos) << none.err;
}

} // namespace
