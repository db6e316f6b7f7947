// Monitor layouts (Logic/Monitor/MonitorLayout.h, Logic/IO/MonitorLayoutIO.h). Oracles:
// write -> read round trips field by field; regions in pixels worked out by hand; every
// malformed file refused with a message naming the file and the field.
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/MonitorLayout.h"

#include <fstream>

namespace {

using namespace mtfn;
using mtfn::test::expectInputError;
using mtfn::test::TempDir;

std::string resource(const std::string& name) {
  return std::string(MTFN_SOURCE_DIR) + "/Resources/MonitorLayouts/" + name;
}

void writeText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(MonitorLayout, ShippedLayoutsLoad) {
  const MonitorLayout sim = readMonitorLayout(resource("simulated.json"));
  EXPECT_EQ(sim.name, "simulated");
  ASSERT_NE(sim.field("sid"), nullptr);
  EXPECT_EQ(sim.field("sid")->kind, MonitorFieldKind::Sid);
  EXPECT_EQ(sim.field("kv")->kind, MonitorFieldKind::Extra);
  EXPECT_FALSE(sim.fluoroRegion.has_value());
  const MonitorLayout panel = readMonitorLayout(resource("angio-side-panel.json"));
  ASSERT_TRUE(panel.fluoroRegion.has_value());
  for (const char* n : {"sid", "primary", "secondary", "zoom"}) EXPECT_NE(panel.field(n), nullptr) << n;
}

TEST(MonitorLayout, RoundTrip) {
  TempDir dir;
  MonitorLayout l;
  l.name = "x";
  l.fluoroRegion = NormalizedRect{0.1, 0.2, 0.5, 0.6};
  MonitorField f;
  f.name = "sid";
  f.kind = MonitorFieldKind::Sid;
  f.region = {0.7, 0.1, 0.25, 0.04};
  f.unit = "mm";
  f.pattern = "SID ([0-9]+)";
  f.min = 600;
  f.max = 1300;
  f.whitelist = "SID0123456789 ";
  l.fields.push_back(f);
  writeMonitorLayout(l, dir.file("l.json"));
  const MonitorLayout r = readMonitorLayout(dir.file("l.json"));
  EXPECT_EQ(r.name, "x");
  ASSERT_TRUE(r.fluoroRegion.has_value());
  EXPECT_DOUBLE_EQ(r.fluoroRegion->height, 0.6);
  ASSERT_EQ(r.fields.size(), 1u);
  EXPECT_EQ(r.fields[0].pattern, f.pattern);
  EXPECT_EQ(r.fields[0].unit, "mm");
  EXPECT_EQ(*r.fields[0].min, 600);
  EXPECT_EQ(*r.fields[0].max, 1300);
  EXPECT_EQ(r.fields[0].whitelist, f.whitelist);
  EXPECT_DOUBLE_EQ(r.fields[0].region.x, 0.7);
}

TEST(MonitorLayout, PixelRegionRoundsOutwardAndScales) {
  const NormalizedRect r{0.72, 0.10, 0.26, 0.05};
  const cv::Rect a = pixelRegion(r, {1280, 1024}, "f");
  EXPECT_EQ(a, cv::Rect(921, 102, 334, 52)); // 921.6 -> 921, 1254.4 -> 1255; 102.4 -> 102, 153.6 -> 154
  const cv::Rect b = pixelRegion(r, {640, 512}, "f");
  EXPECT_EQ(b, cv::Rect(460, 51, 168, 26)); // 460.8 -> 460, 627.2 -> 628; 51.2 -> 51, 76.8 -> 77
  expectInputError(
      [] {
        pixelRegion({0.9, 0.1, 0.2, 0.05}, {1280, 1024}, "field 'sid' region");
      },
      "field 'sid'", "outside the frame");
}

TEST(MonitorLayout, BadFilesNameTheField) {
  TempDir dir;
  const std::string p = dir.file("bad.json");
  auto bad = [&](const std::string& text, const std::string& what) {
    writeText(p, text);
    expectInputError([&] { readMonitorLayout(p); }, p, what);
  };
  bad(R"({"fields": [{"name": "sid", "region": [0.9, 0.1, 0.2, 0.05]}]})", "fields[0] ('sid').region reaches outside");
  bad(R"({"fields": [{"name": "sid", "region": [0.1, 0.1, 0, 0.05]}]})", "width or height <= 0");
  bad(R"({"fields": [{"name": "sid", "region": [0.1, 0.1, 0.05]}]})", "fields[0].region");
  bad(R"({"fields": []})", "'fields' must be a non-empty array");
  bad(R"({"fields": [{"name": "a", "kind": "angle", "region": [0.1, 0.1, 0.1, 0.05]}]})", "fields[0].kind");
  bad(R"({"fields": [{"name": "a", "region": [0.1, 0.1, 0.1, 0.05]}, {"name": "a", "region": [0.1, 0.2, 0.1, 0.05]}]})",
      "appears twice");
  bad(R"({"fields": [{"name": "sid", "region": [0.1, 0.1, 0.1, 0.05], "pattern": "SID ([0-9]+"}]})",
      "not a valid regular expression");
  bad(R"({"fields": [{"name": "sid", "region": [0.1, 0.1, 0.1, 0.05], "unit": "m"}]})", "unit must be");
  bad(R"({"fields": [{"name": "sid", "region": [0.1, 0.1, 0.1, 0.05], "range": [900, 800]}]})",
      "min must be below max");
  bad(R"({"format": "mtfn-carm/1", "fields": []})", "not a monitor layout");
  bad(R"({"fluoro_region": [0.5, 0.5, 0.6, 0.2], "fields": [{"name": "sid", "region": [0.1, 0.1, 0.1, 0.05]}]})",
      "fluoro_region reaches outside");
  bad("{", "not valid JSON");
  expectInputError([&] { readMonitorLayout(dir.file("missing.json")); }, "missing.json", "cannot open");
}

TEST(MonitorLayout, FrameReaderRefusesNonImages) {
  TempDir dir;
  writeText(dir.file("x.png"), "not a png");
  expectInputError([&] { readMonitorFrame(dir.file("x.png")); }, "x.png", "not an image");
  expectInputError([&] { readMonitorFrame(dir.file("none.png")); }, "none.png", "cannot open");
}

} // namespace
