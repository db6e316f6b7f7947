#include "Detection/FiducialDetector.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>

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

/// Median, robust sigma (1.4826 MAD) and 99th percentile of an image, from a
/// subsample for speed.
void robustStats(const cv::Mat& img, double& median, double& sigma, double& high) {
  std::vector<float> v;
  v.reserve(img.total() / 4 + 1);
  for (int r = 0; r < img.rows; r += 2) {
    const float* p = img.ptr<float>(r);
    for (int c = 0; c < img.cols; c += 2) v.push_back(p[c]);
  }
  auto top = v.begin() + static_cast<long>(v.size() * 0.99);
  std::nth_element(v.begin(), top, v.end());
  high = *top;
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  median = *mid;
  for (float& x : v) x = std::abs(x - static_cast<float>(median));
  std::nth_element(v.begin(), mid, v.end());
  sigma = 1.4826 * *mid;
}

/// Centroid and apparent diameter of one blob at full resolution. The local background is
/// a plane fitted to the ring around the blob. The diameter comes from the second moment
/// (a sphere's chord profile sqrt(R^2 - rho^2) has <rho^2> = 0.4 R^2); the centre from a
/// centroid weighted by the profile itself, iterated: with quantum noise of the order of
/// the sphere's contrast, a plain centroid lets far pixels' noise dominate, while the
/// profile-weighted one is close to the matched-filter estimate and, both being
/// symmetric, still unbiased.
bool refineBlob(const cv::Mat& L, Vec2 centre, double diameter, FiducialDetection& out) {
  for (int iter = 0; iter < 6; ++iter) {
    const double rIn = 0.5 * diameter + 2.5, rOut = rIn + 3.0;
    const int x0 = int(std::floor(centre.x() - rOut)), x1 = int(std::ceil(centre.x() + rOut));
    const int y0 = int(std::floor(centre.y() - rOut)), y1 = int(std::ceil(centre.y() + rOut));
    if (x0 < 0 || y0 < 0 || x1 >= L.cols || y1 >= L.rows) return false; // touches the image edge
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
    const double R = 0.5 * diameter;
    double w = 0, s2 = 0, suu = 0, svv = 0, suv = 0, kw = 0, ku = 0, kv = 0;
    for (int y = y0; y <= y1; ++y) {
      const float* row = L.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        const double du = x - centre.x(), dv = y - centre.y(), r2 = du * du + dv * dv;
        if (r2 > rIn * rIn) continue;
        // Signed: clipping negative noise would bias both size and centre.
        const double v = row[x] - (plane[0] + plane[1] * du + plane[2] * dv);
        w += v;
        s2 += v * r2;
        const double K = r2 < R * R ? std::sqrt(1.0 - r2 / (R * R)) : 0.0;
        kw += K * v;
        ku += K * v * du;
        kv += K * v * dv;
        // Profile-weighted second moments for the shape: far less noisy than plain ones.
        suu += K * v * du * du;
        svv += K * v * dv * dv;
        suv += K * v * du * dv;
      }
    }
    if (w <= 0 || kw <= 0) return false;
    const double m2 = s2 / w;
    Eigen::Matrix2d cov;
    cov << suu / kw, suv / kw, suv / kw, svv / kw;
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues();
    out.elongation = ev[0] > 0 ? std::sqrt(ev[1] / ev[0]) : 1e9;
    out.diameterPx = 2.0 * std::sqrt(std::max(m2, 0.0) / 0.4);
    out.strength = w;
    const Vec2 step(ku / kw, kv / kw);
    centre += step;
    out.uv = centre;
    // The size estimate steers the window; keep it within reason of the candidate's.
    diameter = std::clamp(out.diameterPx, 0.5 * diameter, 1.5 * diameter);
    if (step.norm() < 1e-3) break;
  }
  return std::isfinite(out.uv.x()) && out.diameterPx > 0;
}

/// refineBlob on a window around the candidate. Without a residual image the window is
/// first top-hat filtered with a square wider than a sphere's blob can hold (side 0.8 dMax:
/// a disc of diameter d holds no square wider than d / sqrt 2). The opening keeps step
/// edges of bone and plate, which a background plane cannot model and which would pull
/// the centroid by pixels, and removes the sphere.
bool refineLocally(const cv::Mat& fine, const Vec2& c, double diameter, double maxDiameter, FiducialDetection& out) {
  const int side = maxDiameter > 0 ? (int(std::ceil(0.8 * maxDiameter)) | 1) : 0;
  const int reach = int(std::ceil(0.75 * 1.5 * diameter + 8)) + side;
  const cv::Rect roi = cv::Rect(int(c.x()) - reach, int(c.y()) - reach, 2 * reach + 1, 2 * reach + 1) &
                       cv::Rect(0, 0, fine.cols, fine.rows);
  cv::Mat window = fine(roi);
  if (side > 0) {
    cv::Mat th;
    cv::morphologyEx(window, th, cv::MORPH_TOPHAT, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)),
                     cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    window = th;
  }
  const Vec2 offset(roi.x, roi.y);
  if (!refineBlob(window, c - offset, diameter, out)) return false;
  out.uv += offset;
  return true;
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
      if (o.minDiameterPx / c >= 5.0) k = c;
  }
  const cv::Mat source = residual.empty() ? L : residual;
  const cv::Mat coarse = downsampleLevel(source, k);
  const double dMin = o.minDiameterPx / k, dMax = o.maxDiameterPx / k;

  // Matched smoothing (a Gaussian a fifth of the smallest blob) lifts the spheres out of
  // the quantum noise; the background is a box mean over twice the largest blob (O(1) per
  // pixel, unlike a top-hat with a blob-sized disc), so anatomy broader than a sphere
  // drops out. The residual image has no background to remove.
  cv::Mat smooth;
  const double sigmaS = std::max(0.8, 0.2 * dMin);
  cv::GaussianBlur(coarse, smooth, cv::Size(0, 0), sigmaS, sigmaS, cv::BORDER_REPLICATE);
  cv::Mat feature = smooth;
  if (residual.empty()) {
    const int box = 2 * int(std::ceil(dMax)) + 1;
    cv::Mat background;
    cv::blur(smooth, background, cv::Size(box, box), cv::Point(-1, -1), cv::BORDER_REPLICATE);
    feature = smooth - background;
  }
  // Threshold: k robust sigmas above the median, and at least a quarter of the way to the
  // brightest blobs (a clean image has almost no noise to set a threshold by).
  double median, sigma, high;
  robustStats(feature, median, sigma, high);
  const double threshold = std::max(median + o.thresholdSigma * sigma, median + 0.25 * (high - median));
  cv::Mat mask;
  cv::threshold(feature, mask, threshold, 255, cv::THRESH_BINARY);
  mask.convertTo(mask, CV_8U);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));

  // Refinement works on the full-resolution image, lightly smoothed (a symmetric kernel
  // moves no centroid) so that noise neither jitters the centroid nor biases the size.
  cv::Mat fine;
  cv::GaussianBlur(residual.empty() ? L : residual, fine, cv::Size(0, 0), 1.5, 1.5, cv::BORDER_REPLICATE);

  // Outer boundaries of every component, also those lying inside another's hole (a
  // plate's edge response rings the whole frame): RETR_EXTERNAL would drop those.
  std::vector<std::vector<cv::Point>> all;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(mask, all, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  std::vector<std::vector<cv::Point>> contours;
  for (size_t i = 0; i < all.size(); ++i)
    if (hierarchy[i][3] < 0) contours.push_back(all[i]);
  const double expectedAreaMax = M_PI / 4 * dMax * dMax;
  std::vector<FiducialDetection> out;
  for (const auto& contour : contours) {
    const double area = std::max(cv::contourArea(contour), static_cast<double>(contour.size()) / 2);
    const double perim = cv::arcLength(contour, true);
    const double d = std::sqrt(4 * area / M_PI);
    const double circ = perim > 0 ? std::min(1.0, 4 * M_PI * area / (perim * perim)) : 0;
    // The thresholded core of a noisy blob can be much smaller than the blob; the
    // refinement measures the real size.
    if (d < 0.25 * dMin || d > 1.6 * dMax) continue;
    // A merged pair: about twice the area of a blob and clearly not round.
    if (area > 1.6 * expectedAreaMax && circ < 0.8) continue;
    if (circ < o.minCircularity) continue;
    const cv::Moments m = cv::moments(contour);
    if (m.m00 <= 0) continue;
    // Coarse pixel (x, y) covers full-resolution pixels k x .. k x + k - 1: centre k x + (k-1)/2.
    const Vec2 c(k * (m.m10 / m.m00) + (k - 1) / 2.0, k * (m.m01 / m.m00) + (k - 1) / 2.0);
    FiducialDetection det;
    det.circularity = circ;
    if (!refineLocally(fine, c, d * k, residual.empty() ? o.maxDiameterPx : 0.0, det)) continue;
    if (det.diameterPx < 0.75 * o.minDiameterPx || det.diameterPx > 1.25 * o.maxDiameterPx) continue;
    if (det.elongation > o.maxElongation) continue; // a merged pair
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
