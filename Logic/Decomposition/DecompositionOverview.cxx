#include "Decomposition/DecompositionOverview.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <vector>

namespace mtfn {
namespace {

/// Line integral -> 8-bit, window from the 1st to the 99th percentile, high = dark.
cv::Mat window(const cv::Mat& L, double loQ, double hiQ) {
  std::vector<float> v;
  v.reserve(L.total() / 16 + 1);
  for (int y = 0; y < L.rows; y += 4)
    for (int x = 0; x < L.cols; x += 4) v.push_back(L.at<float>(y, x));
  std::sort(v.begin(), v.end());
  const double lo = v[size_t(loQ * (v.size() - 1))], hi = std::max(v[size_t(hiQ * (v.size() - 1))], float(lo + 1e-6));
  cv::Mat out;
  L.convertTo(out, CV_8U, -255.0 / (hi - lo), 255.0 * hi / (hi - lo));
  return out;
}

} // namespace

cv::Mat decompositionOverview(const cv::Mat& L, const FluoroDecomposition& d, double scale) {
  if (L.empty() || L.type() != CV_32FC1 || d.residual.size() != L.size() || d.artifactFree.size() != L.size())
    throw InputError("decomposition overview: image and decomposition must be CV_32F of one size");
  if (!(scale > 0 && scale <= 1)) throw InputError("decomposition overview: scale must be in (0, 1]");
  std::vector<cv::Mat> panels;
  cv::Mat res;
  // The residual is mostly 0: window from 0 to its strongest artefacts.
  double mx;
  cv::minMaxLoc(d.residual, nullptr, &mx);
  d.residual.convertTo(res, CV_8U, mx > 0 ? -255.0 / mx : 0.0, 255.0);
  for (const cv::Mat& g : {window(L, 0.01, 0.99), res, window(d.artifactFree, 0.01, 0.99)}) {
    cv::Mat small, bgr;
    cv::resize(g, small, cv::Size(), scale, scale, cv::INTER_AREA);
    cv::cvtColor(small, bgr, cv::COLOR_GRAY2BGR);
    panels.push_back(bgr);
  }
  // Overlays on the residual panel.
  cv::Mat& mid = panels[1];
  const int shift = 4;
  auto pt = [&](const Vec2& p) {
    return cv::Point(int(p.x() * scale * (1 << shift)), int(p.y() * scale * (1 << shift)));
  };
  for (const CoilTrace& t : d.coilTraces)
    cv::line(mid, pt(t.a), pt(t.b), cv::Scalar(255, 160, 0), 1, cv::LINE_AA, shift);
  for (const DecomposedFiducial& f : d.fiducials)
    cv::circle(mid, pt(f.model.centre), int(f.model.radiusPx * scale * (1 << shift)),
               f.modelled ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 140, 255), 1, cv::LINE_AA, shift);
  cv::Mat out;
  cv::hconcat(panels, out);
  const char* titles[] = {"input", "residual", "artifact-free"};
  for (int i = 0; i < 3; ++i)
    cv::putText(out, titles[i], cv::Point(i * panels[0].cols + 8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  return out;
}

} // namespace mtfn
