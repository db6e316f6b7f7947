// The decomposition's physical models on analytic images: the blurred sphere profile
// against a brute-force 2D convolution, the sphere fit against the simulator's exact
// supersampled chords, the coil traces against exactly drawn lines.
#include "Decomposition/CoilTraces.h"
#include "Decomposition/SphereModel.h"
#include "Decomposition/SphereProfile.h"
#include "Simulation/FrameProjector.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

using namespace mtfn;

namespace {

/// Chord (px) of a sphere of radius R px centred at c, averaged over s x s sub-rays per
/// pixel (parallel rays: the independent reference for the profile).
cv::Mat chordImage(cv::Size size, Vec2 c, double R, int s = 8) {
  cv::Mat out(size, CV_32F, cv::Scalar(0));
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      double acc = 0;
      for (int b = 0; b < s; ++b)
        for (int a = 0; a < s; ++a) {
          const double du = x + (a + 0.5) / s - 0.5 - c.x(), dv = y + (b + 0.5) / s - 0.5 - c.y();
          const double r2 = du * du + dv * dv;
          if (r2 < R * R) acc += 2 * std::sqrt(R * R - r2);
        }
      out.at<float>(y, x) = float(acc / (s * s));
    }
  return out;
}

} // namespace

// The closed-form 3D route (ball * 3D Gaussian, projected) equals the 2D blur of the chord.
TEST(DecompositionModel, BlurredProfileMatchesABruteForceConvolution) {
  const double R = 40, sigma = 4; // kappa 0.1, on a fine grid so the pixel box is negligible
  const cv::Size size(141, 141);
  const Vec2 c(70, 70);
  cv::Mat chord = chordImage(size, c, R, 4), blurred;
  cv::GaussianBlur(chord, blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_CONSTANT);
  double worst = 0, worstTable = 0;
  for (int x = 70; x < 140; ++x) {
    const double t = (x - 70) / R;
    const double ref = blurred.at<float>(70, x) / R; // in units of R
    worst = std::max(worst, std::abs(blurredSphereProfileExact(t, sigma / R) - ref));
    worstTable = std::max(worstTable, std::abs(blurredSphereProfile(t, sigma / R) - ref));
  }
  // Peak 2: the profile to 0.2% of it (the Gaussian kernel is truncated at 4 sigma by OpenCV).
  EXPECT_LT(worst, 4e-3);
  EXPECT_LT(worstTable, 4e-3);
  // Unblurred: the chord itself; far outside: nothing.
  EXPECT_NEAR(blurredSphereProfile(0.6, 0), 2 * std::sqrt(1 - 0.36), 1e-3);
  EXPECT_EQ(blurredSphereProfile(3.0, 0.2), 0.0);
  // The derivatives are the interpolant's: finite differences agree.
  double dt, dk;
  // (inside one table cell: t in [0.93, 0.9325], kappa in [0.07, 0.08])
  const double p = blurredSphereProfile(0.931, 0.073, &dt, &dk);
  EXPECT_NEAR(dt, (blurredSphereProfile(0.9312, 0.073) - blurredSphereProfile(0.9308, 0.073)) / 0.0004,
              0.02 * std::abs(dt) + 1e-3);
  EXPECT_NEAR(dk, (blurredSphereProfile(0.931, 0.074) - blurredSphereProfile(0.931, 0.072)) / 0.002,
              0.02 * std::abs(dk) + 1e-3);
  EXPECT_GT(p, 0);
}

// A supersampled exact sphere, blurred, on a sloped background, with noise: the fit
// recovers centre, radius and amplitude, and subtracting it leaves the noise.
TEST(DecompositionModel, SphereFitRecoversTheSphere) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  for (int trial = 0; trial < 5; ++trial) {
    const Vec2 c(40 + U(rng), 41 + U(rng));
    const double R = 9 + 2 * U(rng), mu = 0.0125, sigma = 0.7;
    cv::Mat img = chordImage(cv::Size(81, 81), c, R) * mu, blurred;
    cv::GaussianBlur(img, blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    for (int y = 0; y < blurred.rows; ++y)
      for (int x = 0; x < blurred.cols; ++x) blurred.at<float>(y, x) += float(1.5 + 0.004 * x - 0.002 * y);
    cv::Mat noise(blurred.size(), CV_32F);
    cv::theRNG().state = 17 + trial;
    cv::randn(noise, 0, 0.005);
    const cv::Mat noisy = blurred + noise;
    SphereModel start;
    start.centre = c + Vec2(0.8, -0.6);
    start.radiusPx = R * 1.1;
    SphereFitOptions fo;
    fo.fitSigma = true; // the noise is far below the contrast here
    const SphereFit f = fitSphereModel(noisy, start, fo);
    ASSERT_TRUE(f.converged) << trial;
    EXPECT_LT((f.model.centre - c).norm(), 0.05) << trial;
    EXPECT_NEAR(f.model.radiusPx, R, 0.05) << trial;
    EXPECT_NEAR(f.model.peak(), 2 * R * mu, 0.01 * 2 * R * mu) << trial;
    // The pixel box adds 1/12 px^2 to the blur's variance.
    EXPECT_NEAR(f.model.sigmaPx, std::sqrt(sigma * sigma + 1.0 / 12), 0.15) << trial;
    EXPECT_LT(f.rmsInside, 1.3 * 0.005) << trial;
    // The model is the blurred sphere: subtracted, no trace of the rim is left.
    cv::Mat model = cv::Mat::zeros(img.size(), CV_32F), sphere;
    addSphereModel(model, f.model);
    cv::GaussianBlur(img, sphere, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    double mx;
    cv::minMaxLoc(cv::abs(model - sphere), nullptr, &mx);
    EXPECT_LT(mx, 0.03 * 2 * R * mu) << trial;
  }
}

// Straight traces of a known cross-section drawn over a smooth background with noise
// below one pixel's: found, their profile's peak right, the rendering close to the truth.
TEST(DecompositionModel, CoilTracesFoundAndRendered) {
  const cv::Size size(512, 512);
  cv::Mat truth(size, CV_32F, cv::Scalar(0));
  // A square loop (like the FG's) and one oblique line: cylinder chords of radius 2 px.
  const double r = 2.0, mu = 0.008;
  auto addLine = [&](Vec2 a, Vec2 b) {
    const Vec2 e = (b - a).normalized();
    const double len = (b - a).norm();
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        double acc = 0;
        for (int sb = 0; sb < 4; ++sb)
          for (int sa = 0; sa < 4; ++sa) {
            const Vec2 p = Vec2(x + (sa + 0.5) / 4 - 0.5, y + (sb + 0.5) / 4 - 0.5) - a;
            const double s = p.dot(e), d = std::abs(p.x() * e.y() - p.y() * e.x());
            if (s >= 0 && s <= len && d < r) acc += 2 * std::sqrt(r * r - d * d);
          }
        truth.at<float>(y, x) += float(mu * acc / 16);
      }
  };
  addLine({100, 100}, {400, 100});
  addLine({400, 100}, {400, 400});
  addLine({400, 400}, {100, 400});
  addLine({100, 400}, {100, 100});
  addLine({60, 470}, {470, 190});
  cv::Mat bg(size, CV_32F);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      bg.at<float>(y, x) = float(2 + 0.5 * std::sin(x / 60.0) * std::cos(y / 80.0) + (x > 250 ? 0.3 : 0.0));
  cv::Mat noise(size, CV_32F);
  cv::theRNG().state = 5;
  const double noiseSigma = 0.03; // the traces peak at 0.032: SNR ~ 1 per pixel
  cv::randn(noise, 0, noiseSigma);
  const cv::Mat L = truth + bg + noise;
  CoilTraceOptions o;
  o.traceWidthPx = 4;
  o.minLengthPx = 80;
  const CoilEstimate ce = estimateCoilTraces(L, o);
  EXPECT_GE(ce.traces.size(), 5u);
  EXPECT_LE(ce.traces.size(), 8u); // a line may be split where it crosses the step, never more
  for (const CoilTrace& t : ce.traces)
    std::cout << "  trace " << t.a.transpose() << " -> " << t.b.transpose() << " peak " << t.peak << " snr " << t.snr
              << "\n";
  for (const CoilTrace& t : ce.traces) EXPECT_NEAR(t.peak, mu * 2 * r, 0.25 * mu * 2 * r);
  // The estimate removes most of the traces' energy.
  const double before = cv::norm(truth), after = cv::norm(truth - ce.image);
  std::cout << "coil traces: " << ce.traces.size() << ", residual energy " << after / before << " of the traces'\n";
  EXPECT_LT(after, 0.3 * before);
  // Where there is no trace (4 px away from every one), the estimate adds little: the
  // ends are placed to a sub-chunk (6 px), the rest is nothing.
  cv::Mat away = truth < 1e-6, far;
  cv::erode(away, far, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  cv::Mat outside;
  ce.image.copyTo(outside, far);
  std::cout << "estimate's energy away from the traces: " << cv::norm(outside) / before << " of the traces'\n";
  EXPECT_LT(cv::norm(outside), 0.1 * before);
}
