#include "Detection/FiducialDetector.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace mtfn {

cv::Mat downsampleLevel(const cv::Mat& image, int k) {
  if (k <= 1) return image.clone();
  const cv::Mat crop = image(cv::Rect(0, 0, (image.cols / k) * k, (image.rows / k) * k));
  cv::Mat out;
  cv::resize(crop, out, cv::Size(image.cols / k, image.rows / k), 0, 0, cv::INTER_AREA); // exact block mean
  return out;
}

namespace {

/// Median and robust sigma (1.4826 MAD) of an image, from a subsample for speed.
void robustStats(const cv::Mat& img, double& median, double& sigma) {
  std::vector<float> v;
  v.reserve(img.total() / 4 + 1);
  for (int r = 0; r < img.rows; r += 2) {
    const float* p = img.ptr<float>(r);
    for (int c = 0; c < img.cols; c += 2) v.push_back(p[c]);
  }
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  median = *mid;
  for (float& x : v) x = std::abs(x - static_cast<float>(median));
  std::nth_element(v.begin(), mid, v.end());
  sigma = 1.4826 * *mid;
}

/// Centroid and apparent diameter of one blob at full resolution: fit a plane to the
/// ring around it (the local background), weight the pixels inside by the line integral
/// above that plane. For a sphere's chord profile sqrt(R^2 - rho^2), <rho^2> = 0.4 R^2.
bool refineBlob(const cv::Mat& L, Vec2 centre, double diameter, FiducialDetection& out) {
  for (int iter = 0; iter < 3; ++iter) {
    const double rIn = 0.5 * diameter + 2.5, rOut = rIn + 3.0;
    const int x0 = int(std::floor(centre.x() - rOut)), x1 = int(std::ceil(centre.x() + rOut));
    const int y0 = int(std::floor(centre.y() - rOut)), y1 = int(std::ceil(centre.y() + rOut));
    if (x0 < 0 || y0 < 0 || x1 >= L.cols || y1 >= L.rows) return false; // touches the image edge
    // Background plane a + b du + c dv from the ring rIn < rho <= rOut.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int y = y0; y <= y1; ++y) {
      const float* row = L.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        const double du = x - centre.x(), dv = y - centre.y(), rho = std::hypot(du, dv);
        if (rho <= rIn || rho > rOut) continue;
        const Eigen::Vector3d f(1, du, dv);
        A += f * f.transpose();
        b += f * row[x];
      }
    }
    const Eigen::Vector3d plane = A.ldlt().solve(b);
    double w = 0, su = 0, sv = 0, s2 = 0;
    for (int y = y0; y <= y1; ++y) {
      const float* row = L.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        const double du = x - centre.x(), dv = y - centre.y();
        if (std::hypot(du, dv) > rIn) continue;
        const double v = row[x] - (plane[0] + plane[1] * du + plane[2] * dv);
        if (v <= 0) continue;
        w += v;
        su += v * x;
        sv += v * y;
        s2 += v * (du * du + dv * dv);
      }
    }
    if (w <= 0) return false;
    const Vec2 c(su / w, sv / w);
    // Second moment about the new centre: <rho^2> - |c - centre|^2.
    const double m2 = s2 / w - (c - centre).squaredNorm();
    centre = c;
    diameter = 2.0 * std::sqrt(std::max(m2, 0.0) / 0.4);
    out.uv = c;
    out.diameterPx = diameter;
    out.strength = w;
  }
  return std::isfinite(out.uv.x()) && out.diameterPx > 0;
}

} // namespace

std::vector<FiducialDetection> detectFiducials(const cv::Mat& L, const FiducialDetectionOptions& o,
                                               const cv::Mat& residual) {
  if (L.empty() || L.type() != CV_32FC1) throw InputError("fiducial detection: expected a CV_32F line-integral image");
  if (!residual.empty() && (residual.size() != L.size() || residual.type() != CV_32FC1))
    throw InputError("fiducial detection: the residual image must be CV_32F of the image's size");
  if (!(o.minDiameterPx > 0) || !(o.maxDiameterPx >= o.minDiameterPx))
    throw InputError("fiducial detection: expected diameters must satisfy 0 < min <= max");

  int k = o.level;
  if (k <= 0) {
    k = 1;
    for (int c : {2, 4, 8})
      if (o.minDiameterPx / c >= 6.0) k = c;
  }
  const cv::Mat source = residual.empty() ? L : residual;
  const cv::Mat coarse = downsampleLevel(source, k);
  const double dMin = o.minDiameterPx / k, dMax = o.maxDiameterPx / k;

  // Background removal: white top-hat with a disc larger than any blob keeps the blobs and
  // drops anatomy broader than them. The residual image needs none.
  cv::Mat feature = coarse;
  if (residual.empty()) {
    const int se = 2 * int(std::ceil(0.75 * dMax)) + 1;
    cv::morphologyEx(coarse, feature, cv::MORPH_TOPHAT, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(se, se)));
  }
  double median, sigma;
  robustStats(feature, median, sigma);
  cv::Mat mask;
  cv::threshold(feature, mask, median + o.thresholdSigma * std::max(sigma, 1e-6), 255, cv::THRESH_BINARY);
  mask.convertTo(mask, CV_8U);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));

  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const double expectedAreaMax = M_PI / 4 * dMax * dMax;
  std::vector<FiducialDetection> out;
  for (const auto& contour : contours) {
    const double area = std::max(cv::contourArea(contour), static_cast<double>(contour.size()) / 2);
    const double perim = cv::arcLength(contour, true);
    const double d = std::sqrt(4 * area / M_PI);
    const double circ = perim > 0 ? std::min(1.0, 4 * M_PI * area / (perim * perim)) : 0;
    if (d < 0.5 * dMin || d > 1.6 * dMax) continue;
    // A merged pair: about twice the area of a blob and clearly not round.
    if (area > 1.6 * expectedAreaMax && circ < 0.8) continue;
    if (circ < o.minCircularity) continue;
    const cv::Moments m = cv::moments(contour);
    if (m.m00 <= 0) continue;
    // Coarse pixel (x, y) covers full-resolution pixels k x .. k x + k - 1: centre k x + (k-1)/2.
    const Vec2 c(k * (m.m10 / m.m00) + (k - 1) / 2.0, k * (m.m01 / m.m00) + (k - 1) / 2.0);
    FiducialDetection det;
    det.circularity = circ;
    if (!refineBlob(L, c, d * k, det)) continue;
    if (det.diameterPx < 0.5 * o.minDiameterPx || det.diameterPx > 1.6 * o.maxDiameterPx) continue;
    out.push_back(det);
  }
  // Two candidates that refined onto overlapping discs are one merged blob: drop both.
  std::vector<char> drop(out.size(), 0);
  for (size_t i = 0; i < out.size(); ++i)
    for (size_t j = i + 1; j < out.size(); ++j)
      if ((out[i].uv - out[j].uv).norm() < 0.5 * (out[i].diameterPx + out[j].diameterPx)) drop[i] = drop[j] = 1;
  std::vector<FiducialDetection> kept;
  for (size_t i = 0; i < out.size(); ++i)
    if (!drop[i]) kept.push_back(out[i]);
  return kept;
}

} // namespace mtfn
