#include "Monitor/TextInkCheck.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>

namespace mtfn {
namespace {

struct PointMarks {
  std::vector<cv::Rect> marks;
  double capHeight = 0; ///< px, the median height of the tall glyphs
};

double median(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : 0.5 * (v[(v.size() - 1) / 2] + v[v.size() / 2]);
}

PointMarks findPointMarksAt(const cv::Mat& rendering, int threshold) {
  PointMarks out;
  if (rendering.empty() || rendering.type() != CV_8UC1) return out;
  const cv::Mat ink = rendering < threshold;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(ink, labels, stats, centroids, 8, CV_32S);
  std::vector<cv::Rect> boxes;
  int maxHeight = 0;
  for (int i = 1; i < n; ++i) {
    boxes.emplace_back(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    maxHeight = std::max(maxHeight, boxes.back().height);
  }
  std::vector<cv::Rect> tall;
  std::vector<int> heights, bottoms;
  for (const cv::Rect& b : boxes)
    if (b.height >= 0.6 * maxHeight) {
      tall.push_back(b);
      heights.push_back(b.height);
      bottoms.push_back(b.y + b.height);
    }
  if (tall.size() < 2) return out;
  const double cap = median(heights), baseline = median(bottoms);
  out.capHeight = cap;
  const auto small = [&](const cv::Rect& b) {
    return b.height <= 0.4 * cap && b.width <= 0.5 * cap && b.width >= 0.08 * cap && b.height >= 0.08 * cap &&
           b.area() >= 0.012 * cap * cap;
  };
  for (const cv::Rect& b : boxes) {
    if (!small(b)) continue;
    const double bottom = b.y + b.height;
    // On the baseline (a comma reaches below it), in the line's lower part.
    if (bottom < baseline - 0.15 * cap || bottom > baseline + 0.45 * cap || b.y < baseline - 0.45 * cap) continue;
    // A colon: a second small dot above, in the same columns.
    bool colon = false;
    for (const cv::Rect& o : boxes)
      if (o != b && small(o) && o.y + o.height <= b.y && o.y >= baseline - 1.1 * cap && o.x < b.x + b.width &&
          b.x < o.x + o.width)
        colon = true;
    if (colon) continue;
    // Between two tall glyphs, each within a cap height of it: the point of a number, not
    // punctuation after the last glyph or a speck at the line's end.
    bool left = false, right = false;
    for (const cv::Rect& t : tall) {
      left |= t.x + t.width <= b.x + 0.5 * b.width && t.x + t.width >= b.x - cap;
      right |= t.x >= b.x + 0.5 * b.width && t.x <= b.x + b.width + cap;
    }
    if (left && right) out.marks.push_back(b);
  }
  return out;
}

/// The check rendering puts the ink's mean at 0 and the background at 255: the midpoint
/// splits them, and a point that JPEG and blur left faint (its darkest a third of the way
/// from the background) shows at a lighter threshold, where a point closer to its digits
/// merges with them; the marks of both.
PointMarks findPointMarks(const cv::Mat& rendering) {
  PointMarks out = findPointMarksAt(rendering, 128);
  for (const cv::Rect& m : findPointMarksAt(rendering, 170).marks) {
    bool known = false;
    for (const cv::Rect& o : out.marks) known |= (m & o).area() > 0;
    if (!known) out.marks.push_back(m);
  }
  return out;
}

} // namespace

std::vector<cv::Rect> decimalPointMarks(const cv::Mat& rendering) { return findPointMarks(rendering).marks; }

double pointMarkCapHeight(const cv::Mat& rendering) { return findPointMarks(rendering).capHeight; }

bool digitShapeAgrees(const cv::Mat& check, const cv::Rect& symbolBox, const std::string& digit) {
  if ((digit != "6" && digit != "9") || check.empty() || check.type() != CV_8UC1) return true;
  const cv::Mat ink = check < 128;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(ink, labels, stats, centroids, 8, CV_32S);
  int maxHeight = 0;
  for (int i = 1; i < n; ++i) maxHeight = std::max(maxHeight, stats.at<int>(i, cv::CC_STAT_HEIGHT));
  // The tall glyph whose centre lies nearest the symbol box's, inside the box widened by half.
  const double cx = symbolBox.x + 0.5 * symbolBox.width;
  int best = 0;
  double bestDistance = 0.5 * symbolBox.width + 0.5 * symbolBox.width;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_HEIGHT) < 0.6 * maxHeight) continue;
    const double d = std::abs(stats.at<int>(i, cv::CC_STAT_LEFT) + 0.5 * stats.at<int>(i, cv::CC_STAT_WIDTH) - cx);
    if (d <= bestDistance) {
      best = i;
      bestDistance = d;
    }
  }
  if (!best) return true;
  const cv::Rect b(stats.at<int>(best, cv::CC_STAT_LEFT), stats.at<int>(best, cv::CC_STAT_TOP),
                   stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  if (b.width > 0.9 * b.height || b.height < 8) return true; // touching glyphs, or too few rows to tell
  // The glyph's holes: background inside its box that does not reach the box's edge.
  cv::Mat background = labels(b) != best;
  cv::Mat padded;
  cv::copyMakeBorder(background, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  cv::floodFill(padded, cv::Point(0, 0), cv::Scalar(0));
  cv::Mat holeLabels, holeStats, holeCentroids;
  const int holes = cv::connectedComponentsWithStats(padded, holeLabels, holeStats, holeCentroids, 4, CV_32S);
  for (int i = 1; i < holes; ++i) {
    const int top = holeStats.at<int>(i, cv::CC_STAT_TOP) - 1, bottom = top + holeStats.at<int>(i, cv::CC_STAT_HEIGHT);
    // Specks, and the small eye a blurred bold tail makes where it touches the bowl, do not count.
    if (holeStats.at<int>(i, cv::CC_STAT_AREA) < 0.04 * b.area() || bottom - top < 0.25 * b.height) continue;
    // A 6's only hole is its bowl, below the upper fifth; a 9's above the lower fifth. A zero's
    // ring (around its dot or slash) reaches both.
    if (digit == "6" && top < 0.2 * b.height) return false;
    if (digit == "9" && bottom > 0.8 * b.height) return false;
  }
  return true;
}

std::vector<cv::Rect> tallGlyphs(const cv::Mat& rendering) {
  std::vector<cv::Rect> out;
  if (rendering.empty() || rendering.type() != CV_8UC1) return out;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(rendering < 128, labels, stats, centroids, 8, CV_32S);
  int maxHeight = 0;
  for (int i = 1; i < n; ++i) maxHeight = std::max(maxHeight, stats.at<int>(i, cv::CC_STAT_HEIGHT));
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_HEIGHT) >= 0.6 * maxHeight)
      out.emplace_back(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
  return out;
}

bool everyGlyphRead(const std::vector<cv::Rect>& glyphs, double capPx, const std::vector<SymbolRead>& symbols) {
  for (const cv::Rect& g : glyphs) {
    const int needed = capPx > 0 ? 1 + static_cast<int>(g.width / (1.3 * capPx)) : 1;
    int read = 0;
    for (const SymbolRead& s : symbols)
      read += !s.text.empty() && std::isalnum(static_cast<unsigned char>(s.text[0])) && s.box.x < g.x + g.width &&
              g.x < s.box.x + s.box.width;
    if (read < needed) return false;
  }
  return true;
}

bool everyPointMarkRead(const std::vector<cv::Rect>& marks, double capPx, const std::vector<SymbolRead>& symbols) {
  for (const cv::Rect& mark : marks) {
    const double x = mark.x + 0.5 * mark.width, slack = capPx / 3;
    bool read = false;
    for (const SymbolRead& s : symbols)
      if ((s.text == "." || s.text == "," || s.text == ":") && x >= s.box.x - slack &&
          x <= s.box.x + s.box.width + slack)
        read = true;
    if (!read) return false;
  }
  return true;
}

} // namespace mtfn
