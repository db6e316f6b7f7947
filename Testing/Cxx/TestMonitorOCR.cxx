// Overlay text by OCR (Logic/Monitor/OverlayReader.h, LayoutDiscovery.h) on simulated
// monitor frames. Oracle: the values the simulator drew. Goals (issue 12): SID and angles
// right on >= 99 % of fields with text >= 14 px and >= 95 % at 10-13 px, and never a wrong
// value reported as valid. The sweep behind these figures: `mtfn experiment monitor-ocr
// --full` (Docs/Monitor.md).
#include "TestSupport.h"

#include "Core/Error.h"
#include "Evaluation/MonitorOcrStudy.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/LayoutDiscovery.h"
#include "Monitor/OverlayReader.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <opencv2/imgproc.hpp>

#include <iostream>

namespace {

using namespace mtfn;

MonitorLayout layoutNamed(const std::string& name) {
  return readMonitorLayout(std::string(MTFN_SOURCE_DIR) + "/Resources/MonitorLayouts/" + name + ".json");
}

OverlayReader& sharedReader() {
  static OverlayReader reader;
  return reader;
}

const cv::Mat& picture() {
  static const cv::Mat p = syntheticFluoroPicture({700, 700}, 11);
  return p;
}

SimulatedMonitorFrame frameWith(const std::map<std::string, std::string>& texts, int px = 20, bool dark = true,
                                double blur = 0) {
  MonitorFrameSpec s;
  s.textPx = px;
  s.darkTheme = dark;
  s.blurSigma = blur;
  s.texts = texts;
  return simulateMonitorFrame(picture(), layoutNamed("simulated"), s);
}

// Asserted: no wrong value ever reported as valid. The recall goals (>= 99 % at >= 14 px,
// >= 95 % at 10-13 px) are printed, not asserted: they are not met yet (Docs/Monitor.md).
TEST(MonitorOCR, SmallSetNeverReportsAWrongValueAsValid) {
  OverlayReader& reader = sharedReader();
  const MonitorLayout layout = layoutNamed("simulated");
  std::vector<MonitorOcrOutcome> outcomes;
  for (const MonitorOcrCase& c : monitorOcrCases(false)) {
    outcomes.push_back(runMonitorOcrCase(reader, layout, picture(), c));
    const MonitorOcrOutcome& o = outcomes.back();
    if (o.correct != 3) {
      std::cout << "  " << o.c.font.substr(o.c.font.rfind('/') + 1) << " " << o.c.textPx << " px x" << o.c.scale
                << " blur " << o.c.blurSigma << " jpeg " << o.c.jpegQuality << " noise " << o.c.noiseSigma
                << (o.c.darkTheme ? " dark" : " light") << " (truth " << o.c.sidMm << ", " << o.c.primaryDeg << ", "
                << o.c.secondaryDeg << "):";
      for (size_t i = 0; i < o.texts.size(); ++i)
        std::cout << " \"" << o.texts[i] << "\" " << o.confidences[i] << "/" << o.minSymbolConfidences[i] << " "
                  << o.verdicts[i] << ";";
      std::cout << "\n";
    }
  }
  int wrong = 0;
  for (const MonitorOcrSummary& s : summarizeMonitorOcr(outcomes)) {
    std::cout << "  " << s.sizeClass << ": " << s.frames << " frames, " << s.correct << " of " << s.fields
              << " fields right, " << s.flagged << " flagged, " << s.wrongValid << " wrong but valid\n";
    wrong += s.wrongValid;
  }
  EXPECT_EQ(wrong, 0);
}

// The held-out sample's two wrong-but-valid reads (`mtfn experiment monitor-ocr --full
// --every 5 --seed 11`, frames 117 and 137, Docs/Monitor.md), rendered again from their case
// parameters, and seed 7's frame 116 of the sample and 391 of the full sweep: "LAO 0" read as
// "LAO 6" in a monospaced font (a dotted zero under blur), "LAO 17.8" as "LAO 178" (a dropped
// point), "10° CAU" as "16° CAU", "LAO 7.6" as "LAO76" (a point JPEG left faint); and the
// held-out frame 135 at 10 px, whose "96.2° LAO" and "4.1° CAU" the profile renderings read
// as "2° LAO" and "41° CAU". Each field is right or flagged, never wrong and valid.
TEST(MonitorOCR, HeldOutMisreadsAreFlaggedNotValid) {
  OverlayReader& reader = sharedReader();
  const MonitorLayout layout = layoutNamed("simulated");
  const auto font = [](const std::string& name) {
    for (const std::string& f : monitorFontFiles())
      if (f.size() >= name.size() && f.compare(f.size() - name.size(), name.size(), name) == 0) return f;
    return std::string();
  };
  struct Held {
    std::string font;
    int px;
    bool dark;
    double blur;
    cv::Size monitor;
    double sid, primary, secondary;
    bool cm;
    int style;
    std::uint64_t seed;
    double noise = 0;
    int jpeg = 0;
  };
  const std::vector<Held> cases{
      {"LiberationMono-Regular.ttf", 11, true, 0.8, {1280, 1024}, 946, 0, 11, false, 0, 6403967359956924197ull},
      {"LiberationSerif-Regular.ttf", 11, false, 0.8, {1280, 1024}, 810, 17.8, -10, true, 1, 1751594996625346355ull},
      {"LiberationMono-Regular.ttf", 10, false, 0, {1920, 1080}, 1180, -47, -10, true, 2, 7194584111787269564ull},
      {"LiberationSans-Regular.ttf",
       10,
       false,
       0.8,
       {1920, 1200},
       1110,
       7.6,
       5.8,
       true,
       1,
       6749930552276002582ull,
       3,
       70},
      {"LiberationSerif-Regular.ttf",
       10,
       true,
       0.8,
       {1920, 1080},
       960,
       96.2,
       -4.1,
       true,
       2,
       14750561783347480365ull,
       3,
       70}};
  for (const Held& h : cases) {
    MonitorOcrCase c;
    c.font = font(h.font);
    if (c.font.empty()) GTEST_SKIP() << h.font << " not installed (fonts-liberation)";
    c.textPx = h.px;
    c.darkTheme = h.dark;
    c.blurSigma = h.blur;
    c.monitor = h.monitor;
    c.sidMm = h.sid;
    c.primaryDeg = h.primary;
    c.secondaryDeg = h.secondary;
    c.sidInCm = h.cm;
    c.style = h.style;
    c.seed = h.seed;
    c.noiseSigma = h.noise;
    c.jpegQuality = h.jpeg;
    const MonitorOcrOutcome o = runMonitorOcrCase(reader, layout, picture(), c);
    std::cout << "  " << h.font << " " << h.px << " px:";
    for (size_t i = 0; i < o.texts.size(); ++i) std::cout << " \"" << o.texts[i] << "\" " << o.verdicts[i] << ";";
    std::cout << "\n";
    EXPECT_EQ(o.wrongValid, 0) << h.font << " " << h.px << " px";
  }
}

TEST(MonitorOCR, GermanLabelsOnTheSidePanelLayout) {
  const MonitorLayout panel = layoutNamed("angio-side-panel");
  MonitorFrameSpec s;
  s.width = 1920;
  s.height = 1200;
  s.textPx = 24;
  s.darkTheme = true;
  s.texts = {
      {"primary", "RAO 25\xC2\xB0"}, {"secondary", "KAU 18\xC2\xB0"}, {"sid", "SID 105 cm"}, {"zoom", "FD 22 cm"}};
  const SimulatedMonitorFrame f = simulateMonitorFrame(picture(), panel, s);
  OverlayReader& reader = sharedReader();
  reader.reset();
  const MonitorReading r = reader.read(f.bgr, panel);
  ASSERT_TRUE(r.geometryValid()) << ::testing::PrintToString(r.flags);
  EXPECT_DOUBLE_EQ(*r.sidMm, 1050);
  EXPECT_DOUBLE_EQ(*r.primaryDeg, -25);
  EXPECT_DOUBLE_EQ(*r.secondaryDeg, -18);
  EXPECT_DOUBLE_EQ(*r.zoomMm, 220);
}

TEST(MonitorOCR, UnchangedRegionsAreNotReadAgain) {
  OverlayReader& reader = sharedReader();
  reader.reset();
  const MonitorLayout layout = layoutNamed("simulated");
  const auto texts =
      std::map<std::string, std::string>{{"sid", "SID 100 cm"}, {"primary", "LAO 30"}, {"secondary", "CRA 5"}};
  const SimulatedMonitorFrame f = frameWith(texts);
  const long before = reader.recognitions();
  const MonitorReading first = reader.read(f.bgr, layout);
  const long afterFirst = reader.recognitions();
  EXPECT_GE(afterFirst - before, 3);
  // Grabber noise only: the same pixels within a few grey levels.
  cv::Mat noisy;
  cv::Mat noise(f.bgr.size(), CV_16SC3);
  cv::randn(noise, 0, 1.5);
  f.bgr.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(noisy, CV_8UC3);
  const MonitorReading second = reader.read(noisy, layout);
  EXPECT_EQ(reader.recognitions(), afterFirst);
  for (const FieldReading& fr : second.fields) EXPECT_FALSE(fr.reread) << fr.name;
  EXPECT_EQ(second.sidMm, first.sidMm);
  // One field changes: only it is read again.
  auto changed = texts;
  changed["sid"] = "SID 115 cm";
  const MonitorReading third = reader.read(frameWith(changed).bgr, layout);
  EXPECT_GT(reader.recognitions(), afterFirst);
  EXPECT_LE(reader.recognitions(), afterFirst + 2); // one field, at most two renderings of it
  EXPECT_DOUBLE_EQ(*third.sidMm, 1150);
  EXPECT_TRUE(third.field("sid")->reread);
  EXPECT_FALSE(third.field("primary")->reread);
}

TEST(MonitorOCR, FailedReadHoldsTheLastGoodValueWithAFlag) {
  OverlayReader& reader = sharedReader();
  reader.reset();
  const MonitorLayout layout = layoutNamed("simulated");
  const MonitorReading good =
      reader.read(frameWith({{"sid", "SID 95 cm"}, {"primary", "RAO 10"}, {"secondary", "CAU 20"}}).bgr, layout);
  ASSERT_TRUE(good.geometryValid());
  // The SID field vanishes, the primary becomes unreadable (a heavy blur), the secondary implausible.
  SimulatedMonitorFrame bad = frameWith({{"secondary", "CAU 99"}, {"primary", "RAO 10"}});
  cv::Mat roi = bad.bgr(pixelRegion(layout.field("primary")->region, bad.bgr.size(), "primary"));
  cv::GaussianBlur(roi, roi, cv::Size(), 9);
  const MonitorReading r = reader.read(bad.bgr, layout);
  const FieldReading* sid = r.field("sid");
  EXPECT_FALSE(sid->valid);
  EXPECT_TRUE(sid->held);
  EXPECT_DOUBLE_EQ(*sid->value, 950);
  EXPECT_NE(std::find(sid->flags.begin(), sid->flags.end(), "absent"), sid->flags.end());
  EXPECT_NE(std::find(sid->flags.begin(), sid->flags.end(), "held_last_good"), sid->flags.end());
  const FieldReading* primary = r.field("primary");
  EXPECT_FALSE(primary->valid);
  EXPECT_DOUBLE_EQ(*primary->value, -10);
  const FieldReading* secondary = r.field("secondary");
  EXPECT_FALSE(secondary->valid);
  EXPECT_NE(std::find(secondary->flags.begin(), secondary->flags.end(), "out_of_range"), secondary->flags.end());
  EXPECT_DOUBLE_EQ(*r.secondaryDeg, -20);
  EXPECT_FALSE(r.geometryValid());
  // Without an earlier good value nothing is held.
  reader.reset();
  const MonitorReading fresh = reader.read(bad.bgr, layout);
  EXPECT_FALSE(fresh.sidMm.has_value());
  EXPECT_FALSE(fresh.field("sid")->held);
}

TEST(MonitorOCR, BadInput) {
  OverlayReader& reader = sharedReader();
  MonitorLayout layout = layoutNamed("simulated");
  EXPECT_THROW(reader.read(cv::Mat(), layout), InputError);
  layout.fields[0].region = {0.9, 0.1, 0.2, 0.05};
  try {
    reader.read(cv::Mat(1024, 1280, CV_8UC3, cv::Scalar(0)), layout);
    ADD_FAILURE() << "no error for a region outside the frame";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'sid'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside the frame"), std::string::npos) << e.what();
  }
  // A black frame: every field absent, nothing valid.
  reader.reset();
  const MonitorReading black = reader.read(cv::Mat(1024, 1280, CV_8UC3, cv::Scalar(0)), layoutNamed("simulated"));
  for (const FieldReading& f : black.fields) {
    EXPECT_FALSE(f.valid);
    EXPECT_EQ(f.flags.front(), "absent") << f.name;
  }
  OverlayReaderOptions o;
  o.tessdataDir = "/nonexistent/tessdata";
  mtfn::test::expectInputError([&] { OverlayReader r(o); }, "/nonexistent/tessdata", "eng.traineddata not found");
}

TEST(MonitorOCR, LayoutFoundWithoutConfiguration) {
  for (cv::Size size : {cv::Size(1280, 1024), cv::Size(1920, 1080)}) {
    MonitorFrameSpec s;
    s.width = size.width;
    s.height = size.height;
    s.textPx = 24; // at 18 px the search still misreads "SID 110 cm" as "SID 110 c" (Docs/Monitor.md)
    s.texts = {{"sid", "SID 110 cm"}, {"primary", "LAO 42\xC2\xB0"}, {"secondary", "KRA 7\xC2\xB0"}, {"kv", "70 kV"}};
    s.decorations = {{{0.03, 0.005, 0.3, 0.06}, "DOE^JOHN 1961"}, {{0.72, 0.9, 0.2, 0.05}, "10:24:13"}};
    const SimulatedMonitorFrame f = simulateMonitorFrame(picture(), layoutNamed("simulated"), s);
    OverlayReader& reader = sharedReader();
    reader.reset();
    const MonitorCrop crop = findFluoroRegion(f.bgr);
    const LayoutSearchResult found = discoverMonitorLayout(reader, f.bgr, crop);
    for (const LayoutSearchLine& l : found.lines)
      std::cout << "  line " << l.box << " \"" << l.text << "\" " << l.kind << "\n";
    ASSERT_NE(found.layout.field("sid"), nullptr);
    ASSERT_NE(found.layout.field("primary"), nullptr);
    ASSERT_NE(found.layout.field("secondary"), nullptr);
    EXPECT_EQ(monitorLayoutProblem(found.layout), "");
    // The found regions hold the drawn text (its box from FreeType reaches below the ink by
    // the baseline's depth, which the ink-based search does not need).
    for (const char* n : {"sid", "primary", "secondary"}) {
      const cv::Rect r = pixelRegion(found.layout.field(n)->region, f.bgr.size(), n);
      EXPECT_GE((r & f.textBoxes.at(n)).area(), 0.8 * f.textBoxes.at(n).area()) << n;
    }
    // Reading with it: the angles right, and no wrong value valid. (The SID is still often
    // flagged with a found layout, whose region is tighter than a configured one: Docs/Monitor.md.)
    reader.reset();
    const MonitorReading read = reader.read(f.bgr, found.layout);
    ASSERT_TRUE(read.field("primary")->valid) << ::testing::PrintToString(read.flags);
    ASSERT_TRUE(read.field("secondary")->valid) << ::testing::PrintToString(read.flags);
    EXPECT_DOUBLE_EQ(*read.primaryDeg, 42);
    EXPECT_DOUBLE_EQ(*read.secondaryDeg, 7);
    if (read.field("sid")->valid) { EXPECT_DOUBLE_EQ(*read.sidMm, 1100); }
  }
}

} // namespace
