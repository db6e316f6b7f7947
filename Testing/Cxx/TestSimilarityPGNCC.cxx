// Oracles of Docs/Algorithms.md §8 for the similarity metrics (PGNCC as in xreg, NCC, gradient NCC).
#include "Core/Error.h"
#include "Similarity/ImageSimilarity.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iostream>
#include <memory>
#include <random>
#include <vector>

namespace {

using namespace mtfn;

/// A smooth, natural-ish texture: white noise blurred at two scales, CV_32F.
cv::Mat smoothRandomField(int w, int h, unsigned seed, double sigmaPx = 3.0) {
  cv::Mat noise(h, w, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat a, b;
  cv::GaussianBlur(noise, a, cv::Size(), sigmaPx);
  cv::GaussianBlur(noise, b, cv::Size(), 3 * sigmaPx);
  return a + 2.0f * b + 5.0f;
}

PatchGradNccOptions radius(int r) {
  PatchGradNccOptions o;
  o.patchRadius = r;
  return o;
}

cv::Mat whiteNoise(int w, int h, unsigned seed) {
  cv::Mat m(h, w, CV_64F);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0.0, 10.0);
  return m;
}

// ---- an independent brute-force reference ----------------------------------------------

int reflect101(int i, int n) {
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
  return i;
}

/// Separable filter with OpenCV's default border (reflect 101), written out by hand.
cv::Mat filterRef(const cv::Mat& a, const std::vector<double>& kx, const std::vector<double>& ky) {
  const int rx = int(kx.size()) / 2, ry = int(ky.size()) / 2;
  cv::Mat tmp(a.size(), CV_64F), out(a.size(), CV_64F);
  for (int i = 0; i < a.rows; ++i)
    for (int j = 0; j < a.cols; ++j) {
      double s = 0;
      for (int k = -rx; k <= rx; ++k) s += kx[size_t(k + rx)] * a.at<double>(i, reflect101(j + k, a.cols));
      tmp.at<double>(i, j) = s;
    }
  for (int i = 0; i < a.rows; ++i)
    for (int j = 0; j < a.cols; ++j) {
      double s = 0;
      for (int k = -ry; k <= ry; ++k) s += ky[size_t(k + ry)] * tmp.at<double>(reflect101(i + k, a.rows), j);
      out.at<double>(i, j) = s;
    }
  return out;
}

void gradientsRef(const cv::Mat& image, cv::Mat& gx, cv::Mat& gy) {
  cv::Mat a;
  image.convertTo(a, CV_64F);
  // cv::GaussianBlur(Size(5, 5), sigma 0), as xreg calls it, does not use a sampled
  // Gaussian: for odd sizes <= 7 with sigma <= 0, getGaussianKernel returns its fixed
  // table, here the binomial 1/16 (1, 4, 6, 4, 1) (variance 1, sigma = 1 px), not the
  // sampled sigma = 1.1 Gaussian the sigma rule would give.
  const std::vector<double> g = {1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0, 1 / 16.0};
  const cv::Mat s = filterRef(a, g, g);
  gx = filterRef(s, {-1, 0, 1}, {1, 2, 1});
  gy = filterRef(s, {1, 2, 1}, {-1, 0, 1});
}

/// exclude: the patch statistics use only the used pixels (MaskMode::ExcludePixels);
/// otherwise a mask only weights the patch (xreg, MaskMode::WeightPatches). bySignal: each
/// patch's weight also times the moving patch's sample sd (PatchWeighting::MovingSignal).
double patchCostsRef(const cv::Mat& m, const cv::Mat& f, int r, const cv::Mat& mask, bool exclude,
                     bool bySignal = false) {
  const int side = 2 * r + 1;
  const double full = side * side;
  double wsum = 0, csum = 0;
  for (int i = 0; i + side <= m.rows; ++i)
    for (int j = 0; j + side <= m.cols; ++j) {
      auto in = [&](int a, int b) { return mask.empty() || !exclude || mask.at<unsigned char>(i + a, j + b) != 0; };
      double w = 1;
      int used = int(full);
      if (!mask.empty()) {
        used = 0;
        for (int a = 0; a < side; ++a)
          for (int b = 0; b < side; ++b) used += mask.at<unsigned char>(i + a, j + b) != 0;
        w = used / full;
      }
      if (w <= 1e-6 || (exclude && used < 3)) continue;
      const double n = exclude ? used : full;
      double mm = 0, fm = 0;
      for (int a = 0; a < side; ++a)
        for (int b = 0; b < side; ++b)
          if (in(a, b)) {
            mm += m.at<double>(i + a, j + b);
            fm += f.at<double>(i + a, j + b);
          }
      mm /= n;
      fm /= n;
      double vm = 0, vf = 0;
      for (int a = 0; a < side; ++a)
        for (int b = 0; b < side; ++b)
          if (in(a, b)) {
            vm += std::pow(m.at<double>(i + a, j + b) - mm, 2);
            vf += std::pow(f.at<double>(i + a, j + b) - fm, 2);
          }
      const double sm = std::max(std::sqrt(vm / (n - 1)), 1e-6), sf = std::max(std::sqrt(vf / (n - 1)), 1e-6);
      double rho = 0;
      for (int a = 0; a < side; ++a)
        for (int b = 0; b < side; ++b)
          if (in(a, b)) rho += (m.at<double>(i + a, j + b) - mm) / sm * ((f.at<double>(i + a, j + b) - fm) / (sf * n));
      if (bySignal) w *= sm;
      wsum += w;
      csum += w * (1 - rho);
    }
  return csum / wsum;
}

double pgnccRef(const cv::Mat& moving, const cv::Mat& fixed, int r, const cv::Mat& mask = cv::Mat(),
                bool exclude = true, bool bySignal = false) {
  cv::Mat mx, my, fx, fy;
  gradientsRef(moving, mx, my);
  gradientsRef(fixed, fx, fy);
  return 0.5 * (patchCostsRef(mx, fx, r, mask, exclude, bySignal) + patchCostsRef(my, fy, r, mask, exclude, bySignal));
}

PatchGradNccOptions signalWeighted(int r = 5) {
  PatchGradNccOptions o = radius(r);
  o.weighting = PatchGradNccOptions::PatchWeighting::MovingSignal;
  return o;
}

// ---- tests ------------------------------------------------------------------------------

TEST(SimilarityPGNCC, GradientsAreGaussian5x5ThenSobel) {
  // OpenCV's kernel for GaussianBlur(Size(5, 5), 0): the fixed binomial table.
  const cv::Mat k = cv::getGaussianKernel(5, 0, CV_64F);
  const double binomial[5] = {1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0, 1 / 16.0};
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(k.at<double>(i), binomial[i]);
  const cv::Mat img = whiteNoise(40, 30, 3);
  cv::Mat gx, gy, rx, ry;
  smoothedSobel(img, gx, gy);
  gradientsRef(img, rx, ry);
  EXPECT_LT(cv::norm(gx, rx, cv::NORM_INF), 1e-12);
  EXPECT_LT(cv::norm(gy, ry, cv::NORM_INF), 1e-12);
}

TEST(SimilarityPGNCC, Oracle8aIdenticalImagesCostOneOverN) {
  const cv::Mat img = smoothRandomField(80, 64, 11);
  for (int r : {5, 10}) {
    const PatchGradNcc metric(img, radius(r));
    const double n = (2 * r + 1) * (2 * r + 1);
    EXPECT_NEAR(metric.cost(img), 1.0 / n, 1e-12) << "r = " << r;
    for (int c = 0; c < 2; ++c) {
      const cv::Mat pc = metric.patchCosts(img, c);
      EXPECT_EQ(pc.rows, 64 - 2 * r);
      EXPECT_EQ(pc.cols, 80 - 2 * r);
      double lo, hi;
      cv::minMaxLoc(pc, &lo, &hi);
      EXPECT_NEAR(lo, 1.0 / n, 1e-11);
      EXPECT_NEAR(hi, 1.0 / n, 1e-11);
    }
  }
  EXPECT_NEAR(PatchGradNcc(img).cost(img), 1.0 / 121.0, 1e-12); // library default r = 5
  // Weighted by the moving patches' spread, every patch still costs 1/N: so does the mean.
  EXPECT_NEAR(PatchGradNcc(img, signalWeighted(5)).cost(img), 1.0 / 121.0, 1e-12);
  EXPECT_NEAR(PatchGradNcc(img, signalWeighted(10)).cost(img), 1.0 / 441.0, 1e-12);
}

TEST(SimilarityPGNCC, Oracle8bAffineIntensityChange) {
  cv::Mat fixed, moving; // double, so the affine maps add no float rounding
  smoothRandomField(72, 72, 5).convertTo(fixed, CV_64F);
  smoothRandomField(72, 72, 6).convertTo(moving, CV_64F);
  moving += 0.5 * fixed; // partly correlated
  const PatchGradNcc metric(fixed);
  const double base = metric.cost(moving);
  EXPECT_NEAR(metric.cost(3.7 * moving + 12.0), base, 1e-6);
  EXPECT_NEAR(metric.cost(0.02 * moving - 4.0), base, 1e-6);
  // Negative scale flips every gradient: rho -> -(N-1)/N on identical images.
  EXPECT_NEAR(metric.cost(-2.0 * fixed + 1.0), 2.0 - 1.0 / 121.0, 1e-9);
  // Signal weights scale with the moving image's gradients, all by the same factor: the
  // weighted mean is invariant too, to changes of either image.
  const PatchGradNcc weighted(fixed, signalWeighted());
  const double wbase = weighted.cost(moving);
  EXPECT_GT(std::abs(wbase - base), 1e-3); // a different average of the same patches
  EXPECT_NEAR(weighted.cost(3.7 * moving + 12.0), wbase, 1e-6);
  EXPECT_NEAR(weighted.cost(0.02 * moving - 4.0), wbase, 1e-6);
  EXPECT_NEAR(PatchGradNcc(5.0 * fixed - 2.0, signalWeighted()).cost(moving), wbase, 1e-6);
}

TEST(SimilarityPGNCC, Oracle8cFlatPatchesCostOneWithoutNaN) {
  const cv::Mat textured = smoothRandomField(64, 64, 8);
  const cv::Mat flat(64, 64, CV_32F, cv::Scalar(3.0f));
  // Flat moving image.
  EXPECT_NEAR(PatchGradNcc(textured).cost(flat), 1.0, 1e-12);
  // Flat fixed image.
  EXPECT_NEAR(PatchGradNcc(flat).cost(textured), 1.0, 1e-12);
  // Half flat (DRR background): the flat patches cost exactly 1, none is NaN.
  cv::Mat half = textured.clone();
  half(cv::Rect(0, 0, 32, 64)).setTo(0.0f);
  const PatchGradNcc metric(textured);
  const cv::Mat pc = metric.patchCosts(half, 0);
  EXPECT_EQ(cv::countNonZero(pc != pc), 0) << "NaN in per-patch costs";
  EXPECT_DOUBLE_EQ(pc.at<double>(10, 5), 1.0); // patch entirely in the flat half (away from its edge)
  EXPECT_TRUE(std::isfinite(metric.cost(half)));
  // A linear ramp has constant gradients (flat gradient patches in the interior).
  cv::Mat ramp(64, 64, CV_32F);
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) ramp.at<float>(i, j) = 0.3f * j + 0.1f * i + 100.0f;
  const cv::Mat rc = metric.patchCosts(ramp, 0);
  EXPECT_EQ(cv::countNonZero(rc != rc), 0);
  EXPECT_DOUBLE_EQ(rc.at<double>(27, 27), 1.0);
  // Signal weighting: a moving image without gradients has no weight anywhere, cost 1; a
  // flat fixed image correlates with nothing, cost 1; half flat stays finite.
  EXPECT_DOUBLE_EQ(PatchGradNcc(textured, signalWeighted()).cost(flat), 1.0);
  EXPECT_NEAR(PatchGradNcc(flat, signalWeighted()).cost(textured), 1.0, 1e-12);
  EXPECT_TRUE(std::isfinite(PatchGradNcc(textured, signalWeighted()).cost(half)));
}

TEST(SimilarityPGNCC, Oracle8eIntegralImagesMatchBruteForce) {
  const cv::Mat fixed = whiteNoise(64, 64, 21), moving = whiteNoise(64, 64, 22) + 0.3 * fixed;
  cv::Mat mask(64, 64, CV_8UC1, cv::Scalar(255));
  cv::circle(mask, {10, 50}, 14, cv::Scalar(0), cv::FILLED);
  mask(cv::Rect(40, 0, 24, 9)).setTo(0);
  using Mode = PatchGradNccOptions::MaskMode;
  using Weighting = PatchGradNccOptions::PatchWeighting;
  for (int r : {2, 5, 10})
    for (bool masked : {false, true})
      for (Mode mode : {Mode::ExcludePixels, Mode::WeightPatches})
        for (Weighting weighting : {Weighting::Uniform, Weighting::MovingSignal}) {
          PatchGradNccOptions o;
          o.patchRadius = r;
          o.maskMode = mode;
          o.weighting = weighting;
          if (masked) o.mask = mask;
          const double got = PatchGradNcc(fixed, o).cost(moving);
          const double ref = pgnccRef(moving, fixed, r, masked ? mask : cv::Mat(), mode == Mode::ExcludePixels,
                                      weighting == Weighting::MovingSignal);
          EXPECT_LT(std::abs(got - ref) / std::abs(ref), 1e-9)
              << "r " << r << " masked " << masked << " exclude " << (mode == Mode::ExcludePixels) << " signal "
              << (weighting == Weighting::MovingSignal) << ": " << got << " vs " << ref;
        }
  // A natural-ish pair with large offsets (integral images grow large): still exact.
  const cv::Mat a = smoothRandomField(64, 64, 31) * 50.0f + 1000.0f, b = smoothRandomField(64, 64, 32) * 50.0f;
  EXPECT_LT(std::abs(PatchGradNcc(a).cost(b) / pgnccRef(b, a, 5) - 1.0), 1e-9);
}

TEST(SimilarityPGNCC, MaskZeroingHalfTheImage) {
  const int w = 80, h = 64, r = 5;
  const cv::Mat fixed = smoothRandomField(w, h, 41), moving = smoothRandomField(w, h, 42) + 0.7 * fixed;
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(0, 0, w / 2, h)).setTo(0); // ignore the left half
  PatchGradNccOptions o;
  o.mask = mask;
  o.maskMode = PatchGradNccOptions::MaskMode::WeightPatches; // xreg's reading first
  const PatchGradNcc metric(fixed, o);

  // Weights: 0 for patches entirely in the left half, the unmasked fraction otherwise.
  const cv::Mat& wts = metric.patchWeights();
  EXPECT_NEAR(cv::sum(wts)[0], 1.0, 1e-12);
  const double n = 121;
  double raw = 0; // sum of unnormalised weights
  for (int j = 0; j < wts.cols; ++j) raw += std::clamp(j + 2 * r + 1 - w / 2, 0, 2 * r + 1) * (2 * r + 1) / n;
  raw *= wts.rows;
  for (int j = 0; j < wts.cols; ++j) {
    const double expected = std::clamp(j + 2 * r + 1 - w / 2, 0, 2 * r + 1) * (2 * r + 1) / n / raw;
    EXPECT_NEAR(wts.at<double>(7, j), expected, 1e-15) << "column " << j;
  }

  const double base = metric.cost(moving);
  EXPECT_LT(std::abs(base - pgnccRef(moving, fixed, r, mask, false)) / base, 1e-9);
  // Changing the moving image deep inside the masked half changes nothing: the gradient
  // support (3 px) plus a patch (2r+1) never reaches a patch with weight > 0.
  cv::Mat changed = moving.clone();
  changed(cv::Rect(0, 0, w / 2 - (2 * r + 1) - 3, h)) = smoothRandomField(w / 2 - 14, h, 43) * 10.0f;
  // (Equal to rounding only: the changed pixels enter the integral images' running sums.)
  EXPECT_NEAR(metric.cost(changed), base, 1e-12);
  // The same change costs something without the mask, and a change in the used half counts.
  const PatchGradNcc unmasked(fixed);
  EXPECT_NE(unmasked.cost(changed), unmasked.cost(moving));
  cv::Mat right = moving.clone();
  right(cv::Rect(w / 2 + 5, 0, 20, h)) = smoothRandomField(20, h, 44) * 10.0f;
  EXPECT_GT(std::abs(metric.cost(right) - base), 1e-3);

  // Excluding masked pixels: the same weights, and now a change anywhere in the masked half
  // beyond the gradient support (3 px) changes nothing, even inside patches that straddle
  // the boundary -- which does change the cost when the mask only weights the patches.
  o.maskMode = PatchGradNccOptions::MaskMode::ExcludePixels;
  const PatchGradNcc excluding(fixed, o);
  for (int j = 0; j < wts.cols; ++j)
    EXPECT_NEAR(excluding.patchWeights().at<double>(7, j), wts.at<double>(7, j), 1e-15);
  const double baseX = excluding.cost(moving);
  EXPECT_LT(std::abs(baseX - pgnccRef(moving, fixed, r, mask, true)) / baseX, 1e-9);
  cv::Mat near = moving.clone();
  near(cv::Rect(0, 0, w / 2 - 3, h)) = smoothRandomField(w / 2 - 3, h, 45) * 10.0f;
  EXPECT_NEAR(excluding.cost(near), baseX, 1e-12);
  EXPECT_GT(std::abs(metric.cost(near) - base), 1e-3);
  EXPECT_GT(std::abs(excluding.cost(right) - baseX), 1e-3);

  // A mask with nothing left is refused.
  o.mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(PatchGradNcc(fixed, o), InputError);
}

// What the signal weighting is for: where the fixed image holds only noise (quantum noise
// in soft tissue) and the moving image a faint structure, that region's patches decide the
// uniform mean as much as the edges do, since NCC normalises the faint gradients up. Weighted
// by the moving gradients' spread they count for little.
TEST(SimilarityPGNCC, SignalWeightingDiscountsPatchesWithoutStructure) {
  const int w = 96, h = 64;
  cv::Mat structure = smoothRandomField(w, h, 81) * 20.0f; // strong texture on the right half
  structure(cv::Rect(0, 0, w / 2, h)).setTo(0.0f);
  cv::Mat noise;
  whiteNoise(w, h, 82).convertTo(noise, CV_32F);
  const cv::Mat fixed = structure + noise; // the left half: noise only
  const auto faint = [&](unsigned seed) {  // the moving image: the structure plus a faint left texture
    cv::Mat m = structure.clone(), t = smoothRandomField(w / 2, h, seed) * 0.05f;
    t.copyTo(m(cv::Rect(0, 0, w / 2, h)));
    return m;
  };
  const cv::Mat a = faint(83), b = faint(84);
  const PatchGradNcc uniform(fixed), weighted(fixed, signalWeighted());
  const double du = std::abs(uniform.cost(a) - uniform.cost(b)), dw = std::abs(weighted.cost(a) - weighted.cost(b));
  std::cout << "faint left texture changed: uniform cost by " << du << ", signal-weighted by " << dw << "\n";
  EXPECT_GT(du, 1e-3); // the uniform mean does see it
  EXPECT_LT(dw, 0.05 * du);
  // Both still prefer the structure aligned: shifting the right half costs more.
  cv::Mat shifted = a.clone();
  structure(cv::Rect(w / 2, 0, w / 2 - 2, h)).copyTo(shifted(cv::Rect(w / 2 + 2, 0, w / 2 - 2, h)));
  EXPECT_LT(weighted.cost(a), weighted.cost(shifted));
  EXPECT_LT(uniform.cost(a), uniform.cost(shifted));
}

TEST(SimilarityPGNCC, MinimumAtTheTrueShift) {
  const cv::Mat big = smoothRandomField(120, 120, 51, 2.0);
  const int w = 96, h = 96, o0 = 12;
  const cv::Mat fixed = big(cv::Rect(o0, o0, w, h)).clone();
  for (int r : {5, 10}) {
    const PatchGradNcc metric(fixed, radius(r));
    auto at = [&](int dx, int dy) { return metric.cost(big(cv::Rect(o0 + dx, o0 + dy, w, h)).clone()); };
    const double c0 = at(0, 0);
    for (int d : {1, 2}) {
      EXPECT_LT(c0, at(d, 0));
      EXPECT_LT(c0, at(-d, 0));
      EXPECT_LT(c0, at(0, d));
      EXPECT_LT(c0, at(0, -d));
    }
    EXPECT_LT(at(1, 0), at(2, 0));
    EXPECT_LT(at(-1, 0), at(-2, 0));
    EXPECT_LT(at(0, 1), at(0, 2));
    EXPECT_LT(at(0, -1), at(0, -2));
  }
}

TEST(SimilarityPGNCC, ThreadCountDoesNotChangeTheResult) {
  const cv::Mat fixed = smoothRandomField(101, 77, 61), moving = smoothRandomField(101, 77, 62);
  double first = 0;
  for (int t : {1, 2, 3, 7}) {
    PatchGradNccOptions o;
    o.threads = t;
    const double c = PatchGradNcc(fixed, o).cost(moving);
    if (t == 1) first = c;
    EXPECT_EQ(c, first) << t << " threads";
  }
  double firstSignal = 0;
  for (int t : {1, 2, 3, 7}) {
    PatchGradNccOptions o = signalWeighted();
    o.threads = t;
    const double c = PatchGradNcc(fixed, o).cost(moving);
    if (t == 1) firstSignal = c;
    EXPECT_EQ(c, firstSignal) << t << " threads, signal-weighted";
  }
}

TEST(SimilarityPGNCC, RefusesBadInput) {
  const cv::Mat img = smoothRandomField(32, 32, 1);
  EXPECT_THROW(PatchGradNcc(cv::Mat{}), InputError);
  EXPECT_THROW(PatchGradNcc(img, radius(0)), InputError);
  EXPECT_THROW(PatchGradNcc(img, radius(16)), InputError); // 33 > 32
  EXPECT_THROW(PatchGradNcc(img).cost(smoothRandomField(31, 32, 2)), InputError);
  PatchGradNccOptions o;
  o.mask = cv::Mat(32, 32, CV_32F, cv::Scalar(1));
  EXPECT_THROW(PatchGradNcc(img, o), InputError);
  cv::Mat rgb(32, 32, CV_32FC3);
  EXPECT_THROW(PatchGradNcc(img).cost(rgb), InputError);
}

TEST(SimilarityWholeImage, NccAndGradNccBehindOneInterface) {
  const cv::Mat fixed = smoothRandomField(64, 48, 71), other = smoothRandomField(64, 48, 72);
  std::vector<std::unique_ptr<ImageSimilarity>> metrics;
  metrics.push_back(std::make_unique<PatchGradNcc>(fixed));
  metrics.push_back(std::make_unique<Ncc>(fixed));
  metrics.push_back(std::make_unique<GradNcc>(fixed));
  for (const auto& m : metrics) {
    SCOPED_TRACE(m->name());
    EXPECT_EQ(m->size(), fixed.size());
    const double same = m->cost(fixed);
    EXPECT_LT(same, 0.01);
    EXPECT_GT(m->cost(other), same + 0.1);
    EXPECT_NEAR(m->cost(2.0 * other + 3.0), m->cost(other), 1e-6);
    EXPECT_GT(m->cost(-1.0 * fixed), 1.9);
  }
  EXPECT_NEAR(Ncc(fixed).cost(fixed), 0.0, 1e-12);
  EXPECT_NEAR(Ncc(fixed).cost(-1.0 * fixed), 2.0, 1e-12);
  EXPECT_NEAR(GradNcc(fixed).cost(fixed), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(Ncc(fixed).cost(cv::Mat(48, 64, CV_32F, cv::Scalar(2.0f))), 1.0);

  // Whole-image NCC equals the textbook Pearson correlation on the used pixels.
  cv::Mat mask(48, 64, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(10, 5, 30, 30)).setTo(255);
  cv::Mat a, b;
  fixed(cv::Rect(10, 5, 30, 30)).convertTo(a, CV_64F);
  other(cv::Rect(10, 5, 30, 30)).convertTo(b, CV_64F);
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa);
  cv::meanStdDev(b, mb, sb);
  const double rho = cv::mean((a - ma[0]).mul(b - mb[0]))[0] / (sa[0] * sb[0]);
  EXPECT_NEAR(Ncc(fixed, NccOptions{mask}).cost(other), 1.0 - rho, 1e-12);
}

} // namespace
