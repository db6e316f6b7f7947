// Text lines are found without OCR first (ink that differs from the monitor background,
// joined along rows), so Tesseract reads a dozen or two short lines instead of a whole
// page: a page-segmentation pass over a 1920 x 1200 frame takes seconds.
#include "Monitor/LayoutDiscovery.h"

#include "Monitor/FieldParsing.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <regex>

namespace mtfn {
namespace {

int modalGrey(const cv::Mat& g, const cv::Mat& mask) {
  int channels[] = {0};
  int bins[] = {256};
  float range[] = {0, 256};
  const float* ranges[] = {range};
  cv::Mat hist;
  cv::calcHist(&g, 1, channels, mask, hist, 1, bins, ranges);
  cv::Point maxAt;
  cv::minMaxLoc(hist, nullptr, nullptr, nullptr, &maxAt);
  return maxAt.y;
}

/// Boxes of text lines in the search area (mask 255).
std::vector<cv::Rect> textLines(const cv::Mat& g, const cv::Mat& searchMask) {
  const int bg = modalGrey(g, searchMask);
  cv::Mat diff;
  cv::absdiff(g, cv::Scalar(bg), diff);
  cv::Mat ink = (diff > 40) & searchMask;
  const int joinX = std::max(7, g.cols / 110);
  cv::Mat joined;
  cv::dilate(ink, joined, cv::getStructuringElement(cv::MORPH_RECT, {joinX, 3}));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(joined, labels, stats, centroids, 8, CV_32S);
  std::vector<cv::Rect> boxes;
  const int maxH = std::max(40, g.rows / 12);
  for (int i = 1; i < n; ++i) {
    const cv::Rect b(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                     stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    if (b.height < 6 || b.height > maxH || b.width < b.height) continue;
    boxes.push_back(b);
  }
  // Label and value in separate columns of one row: one line when the gap is under three heights.
  std::sort(boxes.begin(), boxes.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.x < b.x; });
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < boxes.size() && !merged; ++i)
      for (size_t j = i + 1; j < boxes.size() && !merged; ++j) {
        const cv::Rect &a = boxes[i], &b = boxes[j];
        const int overlap = std::min(a.y + a.height, b.y + b.height) - std::max(a.y, b.y);
        const int h = std::max(a.height, b.height);
        const int gap = std::max(a.x, b.x) - std::min(a.x + a.width, b.x + b.width);
        if (overlap > 0.6 * std::min(a.height, b.height) && gap < 3 * h) {
          boxes[i] = a | b;
          boxes.erase(boxes.begin() + static_cast<long>(j));
          merged = true;
        }
      }
  }
  std::sort(boxes.begin(), boxes.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  if (boxes.size() > 40) boxes.resize(40);
  return boxes;
}

/// The region a field gets: the line widened to the right for longer values and padded
/// up and down by at most half the gap to the lines above and below.
cv::Rect fieldRegion(const cv::Rect& line, const std::vector<cv::Rect>& all, const cv::Mat& searchMask) {
  int up = line.height * 3 / 5, down = line.height * 3 / 5;
  for (const cv::Rect& o : all) {
    if (o == line) continue;
    const bool columns =
        std::min(o.x + o.width, line.x + line.width + line.width / 2) > std::max(o.x, line.x - line.height);
    if (!columns) continue;
    if (o.y + o.height <= line.y) up = std::min(up, (line.y - (o.y + o.height)) / 2);
    if (o.y >= line.y + line.height) down = std::min(down, (o.y - (line.y + line.height)) / 2);
  }
  cv::Rect r(line.x - line.height / 2, line.y - up, line.width + line.height / 2 + line.width / 2 + line.height,
             line.height + up + down);
  r &= cv::Rect(0, 0, searchMask.cols, searchMask.rows);
  // Never into the fluoroscopic region: shrink from the right until the region is all search area.
  while (r.width > line.width && cv::countNonZero(searchMask(r)) < r.area()) r.width -= std::max(1, line.height / 4);
  return r;
}

} // namespace

LayoutSearchResult discoverMonitorLayout(OverlayReader& reader, const cv::Mat& frame, const MonitorCrop& crop) {
  const cv::Mat g = monitorGrey(frame);
  cv::Mat search(g.size(), CV_8U, cv::Scalar(255));
  LayoutSearchResult out;
  out.layout.name = "discovered";
  if (crop.found) {
    const int m = std::max(2, std::min(g.cols, g.rows) / 100);
    const cv::Rect excluded = (crop.rect - cv::Point(m, m) + cv::Size(2 * m, 2 * m)) & cv::Rect(0, 0, g.cols, g.rows);
    search(excluded).setTo(0);
    if (!crop.hasFlag("no_monitor_border")) out.layout.fluoroRegion = normalizedRegion(crop.rect, g.size());
  }
  const std::vector<cv::Rect> lines = textLines(g, search);
  struct Claim {
    MonitorField field;
    double confidence = -1;
  };
  std::map<MonitorFieldKind, Claim> claims;
  const MonitorFieldKind kinds[] = {MonitorFieldKind::Sid, MonitorFieldKind::Primary, MonitorFieldKind::Secondary,
                                    MonitorFieldKind::Zoom};
  // Each line is read once with every label's letters allowed, which finds its label; only
  // lines with a known label are read again with that kind's own whitelist (a union of all
  // labels' letters lets Tesseract misread values: "SID 110 c" for "SID 110 cm"). A line
  // per kind of field, read once or twice, keeps the search near 0.2 s where reading every
  // line with every kind's whitelist took a second.
  std::string anyLabel;
  for (MonitorFieldKind k : kinds)
    for (char c : defaultFieldWhitelist(k))
      if (anyLabel.find(c) == std::string::npos) anyLabel.push_back(c);
  // Tries `k` on a line; true when the line claims (or already claimed) the kind.
  auto tryKind = [&](MonitorFieldKind k, const cv::Rect& region, LayoutSearchLine& l) {
    const LineRead read = reader.readLine(g(region), defaultFieldWhitelist(k));
    if (read.absent) return false;
    MonitorField f;
    f.kind = k;
    f.name = monitorFieldKindName(k);
    f.region = normalizedRegion(region, g.size());
    const ParsedField p = parseFieldText(f, read.text);
    // A SID label with a number claims the field even when the unit was misread here: the
    // reads with the layout check the whole line again.
    static const std::regex sidLike("(SID|S1D|S10|FDA|FFA)[: ]*[0-9]{2,4}.*");
    const bool sidClaim = k == MonitorFieldKind::Sid && std::regex_match(normalizeOverlayText(read.text), sidLike);
    if (!p.value && !sidClaim) return false;
    // Signed angles without a label are too ambiguous to claim a field from.
    if ((k == MonitorFieldKind::Primary || k == MonitorFieldKind::Secondary) && p.labelText.empty()) return false;
    l.text = read.text;
    l.kind = f.name;
    Claim& c = claims[k];
    if (read.confidence > c.confidence) c = {f, read.confidence};
    return true;
  };
  std::vector<std::pair<cv::Rect, size_t>> unlabelled; // region, index into out.lines
  for (const cv::Rect& line : lines) {
    const cv::Rect region = fieldRegion(line, lines, search);
    LayoutSearchLine l{line, "", ""};
    const LineRead first = reader.readLine(g(region), anyLabel);
    if (first.absent) {
      out.lines.push_back(l);
      continue;
    }
    l.text = first.text;
    const std::string t = normalizeOverlayText(first.text);
    std::vector<MonitorFieldKind> labelled;
    static const std::regex sidLabel("(^|[^A-Z])(SID|S1D|S10|SI0|FDA|FFA)"), primaryLabel("LAO|RAO"),
        secondaryLabel("CRA|CAU|KRA|KAU"), zoomLabel("ZOOM|FOV|FORMAT|FELD|FIELD|(^|[^A-Z])FD");
    if (std::regex_search(t, sidLabel)) labelled.push_back(MonitorFieldKind::Sid);
    if (std::regex_search(t, primaryLabel)) labelled.push_back(MonitorFieldKind::Primary);
    if (std::regex_search(t, secondaryLabel)) labelled.push_back(MonitorFieldKind::Secondary);
    if (std::regex_search(t, zoomLabel)) labelled.push_back(MonitorFieldKind::Zoom);
    bool claimed = false;
    for (MonitorFieldKind k : labelled)
      if (tryKind(k, region, l)) {
        claimed = true;
        break;
      }
    if (!claimed && labelled.empty()) unlabelled.emplace_back(region, out.lines.size());
    out.lines.push_back(l);
  }
  // A kind still missing: its label may have been misread in the first pass, so the lines
  // without a label are tried with that kind's own whitelist (the slow path).
  for (MonitorFieldKind k : kinds) {
    if (claims.count(k) || k == MonitorFieldKind::Zoom) continue;
    for (const auto& [region, index] : unlabelled)
      if (out.lines[index].kind.empty() && tryKind(k, region, out.lines[index])) break;
  }
  for (auto& [kind, claim] : claims) out.layout.fields.push_back(claim.field);
  return out;
}

} // namespace mtfn
