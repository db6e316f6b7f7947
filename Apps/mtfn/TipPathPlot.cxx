#include "TipPathPlot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace mtfn::cli {

namespace {

struct Series {
  std::vector<cv::Point2d> points;
  cv::Scalar colour;
  bool dots = false;
  std::string label;
};

std::string number(double x) {
  char b[32];
  std::snprintf(b, sizeof b, std::abs(x) >= 100 ? "%.0f" : "%.1f", x);
  return b;
}

/// One chart in `area` of `img`: axes, 5 ticks per axis with labels, the series, a legend.
void chart(cv::Mat& img, const cv::Rect& area, const std::string& title, const std::string& yLabel,
           const std::vector<Series>& series, bool fromZero = false) {
  const cv::Rect plot(area.x + 60, area.y + 30, area.width - 80, area.height - 70);
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& s : series)
    for (const auto& p : s.points) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (fromZero) y0 = std::min(y0, 0.0);
  if (x1 - x0 < 1e-9) x1 = x0 + 1;
  if (y1 - y0 < 1e-9) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  if (!fromZero) y0 -= pad;
  y1 += pad;
  auto at = [&](const cv::Point2d& p) {
    return cv::Point(int(std::lround(plot.x + (p.x - x0) / (x1 - x0) * plot.width)),
                     int(std::lround(plot.y + plot.height - (p.y - y0) / (y1 - y0) * plot.height)));
  };
  const cv::Scalar ink(40, 40, 40), grid(225, 225, 225);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  for (int k = 0; k <= 4; ++k) {
    const double x = x0 + k * (x1 - x0) / 4, y = y0 + k * (y1 - y0) / 4;
    const cv::Point px = at({x, y0}), py = at({x0, y});
    cv::line(img, {px.x, plot.y}, {px.x, plot.y + plot.height}, grid);
    cv::line(img, {plot.x, py.y}, {plot.x + plot.width, py.y}, grid);
    cv::putText(img, number(x), {px.x - 12, plot.y + plot.height + 18}, font, 0.4, ink, 1, cv::LINE_AA);
    cv::putText(img, number(y), {area.x + 8, py.y + 4}, font, 0.4, ink, 1, cv::LINE_AA);
  }
  cv::rectangle(img, plot, ink);
  cv::putText(img, title, {area.x + 120, area.y + 20}, font, 0.5, ink, 1, cv::LINE_AA);
  cv::putText(img, "time (s)", {plot.x + plot.width / 2 - 30, area.y + area.height - 12}, font, 0.4, ink, 1,
              cv::LINE_AA);
  cv::putText(img, yLabel, {area.x + 8, area.y + 20}, font, 0.4, ink, 1, cv::LINE_AA);
  int legend = 0;
  for (const auto& s : series) {
    for (size_t k = 0; k < s.points.size(); ++k) {
      if (s.dots) cv::circle(img, at(s.points[k]), 2, s.colour, cv::FILLED, cv::LINE_AA);
      else if (k > 0) cv::line(img, at(s.points[k - 1]), at(s.points[k]), s.colour, 1, cv::LINE_AA);
    }
    if (s.label.empty()) continue;
    const cv::Point l(plot.x + 10 + 130 * (legend % 4), plot.y + 16 + 16 * (legend / 4));
    if (s.dots) cv::circle(img, l + cv::Point(6, -4), 3, s.colour, cv::FILLED, cv::LINE_AA);
    else cv::line(img, l + cv::Point(0, -4), l + cv::Point(14, -4), s.colour, 2, cv::LINE_AA);
    cv::putText(img, s.label, l + cv::Point(20, 0), font, 0.4, ink, 1, cv::LINE_AA);
    ++legend;
  }
}

} // namespace

cv::Mat drawTipPath(const std::vector<TipPathSample>& samples) {
  cv::Mat img(480, 1200, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[3] = {{200, 80, 0}, {0, 150, 0}, {0, 0, 210}}; // x blue, y green, z red (BGR)
  const char* axes[3] = {"x", "y", "z"};
  std::vector<Series> path;
  for (int a = 0; a < 3; ++a) {
    Series nav{{}, colours[a], true, std::string(axes[a]) + " navigated"};
    Series truth{{}, colours[a], false, std::string(axes[a]) + " truth"};
    for (const auto& s : samples) {
      nav.points.emplace_back(s.t, s.tip[a]);
      if (s.truth) truth.points.emplace_back(s.t, (*s.truth)[a]);
    }
    path.push_back(nav);
    if (!truth.points.empty()) path.push_back(truth);
  }
  chart(img, cv::Rect(0, 0, 600, 480), "needle tip in the CT (Eq. 2)", "LPS mm", path);
  Series e3{{}, cv::Scalar(0, 0, 210), true, "3D tip (Eq. 2)"}, e2{{}, cv::Scalar(200, 80, 0), true, "2D tip (Eq. 1)"};
  for (const auto& s : samples) {
    if (s.error3dMm) e3.points.emplace_back(s.t, *s.error3dMm);
    if (s.error2dMm) e2.points.emplace_back(s.t, *s.error2dMm);
  }
  std::vector<Series> errors;
  if (!e3.points.empty()) errors.push_back(e3);
  if (!e2.points.empty()) errors.push_back(e2);
  chart(img, cv::Rect(600, 0, 600, 480), "tip error against the truth (2D at the detector)", "mm", errors, true);
  return img;
}

} // namespace mtfn::cli
