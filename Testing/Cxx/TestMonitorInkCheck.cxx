// The ink checks of the overlay OCR (Logic/Monitor/TextInkCheck.h) on lines drawn with
// OpenCV's Hershey font, so the oracle (where the point is, which glyph is a ring) is known by
// construction and independent of Tesseract.
#include "TestSupport.h"

#include "Monitor/TextInkCheck.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace {

using namespace mtfn;

/// Dark text on white at a cap height of about 34 px (the renderings' scale), with the x
/// extent of each character (px), measured by drawing the prefixes.
cv::Mat line(const std::string& text, std::vector<std::pair<int, int>>* extents = nullptr) {
  cv::Mat img(70, 40 + 30 * static_cast<int>(text.size()), CV_8UC1, cv::Scalar(255));
  const double scale = 1.4;
  const int thickness = 4;
  cv::putText(img, text, {10, 50}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0), thickness);
  if (extents) {
    int baseline = 0;
    for (size_t i = 0; i < text.size(); ++i) {
      const int x0 =
          i ? cv::getTextSize(text.substr(0, i), cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline).width : 0;
      const int x1 =
          cv::getTextSize(text.substr(0, i + 1), cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline).width;
      extents->emplace_back(10 + x0, 10 + x1);
    }
  }
  return img;
}

std::vector<SymbolRead> symbolsOf(const std::string& text, const std::vector<std::pair<int, int>>& extents) {
  std::vector<SymbolRead> out;
  for (size_t i = 0; i < text.size(); ++i)
    if (text[i] != ' ')
      out.push_back(
          {std::string(1, text[i]), 99, cv::Rect(extents[i].first, 16, extents[i].second - extents[i].first, 34)});
  return out;
}

TEST(MonitorInkCheck, DecimalPointFoundBetweenDigitsOnly) {
  std::vector<std::pair<int, int>> x;
  const cv::Mat withPoint = line("LAO 17.8", &x);
  const std::vector<cv::Rect> marks = decimalPointMarks(withPoint);
  ASSERT_EQ(marks.size(), 1u);
  const double centre = marks[0].x + 0.5 * marks[0].width;
  EXPECT_GT(centre, x[5].second - 4); // after the 7
  EXPECT_LT(centre, x[7].first + 4);  // before the 8
  EXPECT_TRUE(decimalPointMarks(line("LAO 178")).empty());
  EXPECT_TRUE(decimalPointMarks(line("SID: 81 cm")).empty()); // a colon's lower dot
  EXPECT_TRUE(decimalPointMarks(line("RAO 46.")).empty());    // punctuation after the last glyph
  EXPECT_GT(pointMarkCapHeight(withPoint), 20);
  // A point that JPEG and blur left faint (grey 150 where the strokes are 0) still counts.
  std::vector<std::pair<int, int>> xs;
  cv::Mat faint = line("LAO 17 8", &xs);
  cv::circle(faint, {(xs[5].second + xs[7].first) / 2, 47}, 3, cv::Scalar(150), cv::FILLED);
  EXPECT_EQ(decimalPointMarks(faint).size(), 1u);
}

TEST(MonitorInkCheck, DroppedOrMovedPointIsCaught) {
  std::vector<std::pair<int, int>> x;
  const cv::Mat img = line("LAO 17.8", &x);
  const std::vector<cv::Rect> marks = decimalPointMarks(img);
  const double cap = pointMarkCapHeight(img);
  ASSERT_EQ(marks.size(), 1u);
  // Read with the point where the ink has it.
  EXPECT_TRUE(everyPointMarkRead(marks, cap, symbolsOf("LAO 17.8", x)));
  // "178": the point dropped.
  std::vector<SymbolRead> dropped = symbolsOf("LAO 17.8", x);
  dropped.erase(std::remove_if(dropped.begin(), dropped.end(), [](const SymbolRead& s) { return s.text == "."; }),
                dropped.end());
  EXPECT_FALSE(everyPointMarkRead(marks, cap, dropped));
  // "1.78": a point, but over the wrong gap.
  std::vector<SymbolRead> moved = dropped;
  moved.push_back({".", 99, cv::Rect(x[4].second - 2, 40, 6, 8)});
  EXPECT_FALSE(everyPointMarkRead(marks, cap, moved));
  // No marks: nothing to read.
  EXPECT_TRUE(everyPointMarkRead({}, cap, dropped));
}

TEST(MonitorInkCheck, GlyphLeftOutIsCaught) {
  std::vector<std::pair<int, int>> x;
  const cv::Mat img = line("LAO 17.8", &x);
  const std::vector<cv::Rect> glyphs = tallGlyphs(img);
  // L A O 1 7 8, some of the letters touching (they count once); the point is not tall.
  EXPECT_GE(glyphs.size(), 4u);
  EXPECT_LE(glyphs.size(), 6u);
  const double cap = pointMarkCapHeight(img);
  EXPECT_TRUE(everyGlyphRead(glyphs, cap, symbolsOf("LAO 17.8", x)));
  std::vector<SymbolRead> without1 = symbolsOf("LAO 17.8", x);
  without1.erase(std::remove_if(without1.begin(), without1.end(), [](const SymbolRead& s) { return s.text == "1"; }),
                 without1.end());
  EXPECT_FALSE(everyGlyphRead(glyphs, cap, without1)); // "LAO 7.8"
  // A blob three cap heights wide (three glyphs run together) read as one digit, then as three.
  const std::vector<cv::Rect> blob{cv::Rect(10, 10, 90, 30)};
  EXPECT_FALSE(everyGlyphRead(blob, 30, {{"2", 99, cv::Rect(10, 10, 90, 30)}}));
  EXPECT_TRUE(everyGlyphRead(
      blob, 30,
      {{"9", 99, cv::Rect(10, 10, 30, 30)}, {"6", 99, cv::Rect(40, 10, 30, 30)}, {"2", 99, cv::Rect(70, 10, 30, 30)}}));
}

TEST(MonitorInkCheck, DottedZeroIsNotASix) {
  // A monospaced font's dotted zero: a ring around a dot.
  cv::Mat zero(70, 60, CV_8UC1, cv::Scalar(255));
  cv::ellipse(zero, {30, 33}, {11, 17}, 0, 0, 360, cv::Scalar(0), 4);
  cv::circle(zero, {30, 33}, 3, cv::Scalar(0), cv::FILLED);
  const cv::Rect box(16, 10, 28, 46);
  EXPECT_FALSE(digitShapeAgrees(zero, box, "6"));
  EXPECT_FALSE(digitShapeAgrees(zero, box, "9"));
  EXPECT_TRUE(digitShapeAgrees(zero, box, "0"));
  // A slashed zero: two holes, one reaching the top.
  cv::Mat slashed(70, 60, CV_8UC1, cv::Scalar(255));
  cv::ellipse(slashed, {30, 33}, {11, 17}, 0, 0, 360, cv::Scalar(0), 4);
  cv::line(slashed, {22, 48}, {38, 18}, cv::Scalar(0), 3);
  EXPECT_FALSE(digitShapeAgrees(slashed, box, "6"));
  // Real sixes and nines are open where those digits are.
  std::vector<std::pair<int, int>> x;
  const cv::Mat digits = line("69", &x);
  EXPECT_TRUE(digitShapeAgrees(digits, cv::Rect(x[0].first, 0, x[0].second - x[0].first, 70), "6"));
  EXPECT_TRUE(digitShapeAgrees(digits, cv::Rect(x[1].first, 0, x[1].second - x[1].first, 70), "9"));
  // ... and a 9 read where the ink is a 6 is caught by the same holes.
  EXPECT_FALSE(digitShapeAgrees(digits, cv::Rect(x[0].first, 0, x[0].second - x[0].first, 70), "9"));
}

} // namespace
