#include "Similarity/ImageSimilarity.h"

#include "Core/Error.h"
#include "Core/Parallel.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mtfn {
namespace {

constexpr double kSdClamp = 1e-6;    // xreg's lower bound on a patch's standard deviation
constexpr double kWeightSkip = 1e-6; // patches with weight <= this are skipped
// A patch's sum of squared deviations below this fraction of the whole component's sum
// of squares (the largest integral-image entry) is rounding noise of the O(1) sums: the
// patch is flat (rho = 0). Rounding of the differences is ~1e-15 of that entry.
constexpr double kFlatRelative = 1e-13;

cv::Mat toDouble(const cv::Mat& image, const char* what) {
  if (image.empty()) throw InputError(std::string(what) + " image is empty");
  if (image.channels() != 1) throw InputError(std::string(what) + " image must have one channel");
  if (image.depth() != CV_32F && image.depth() != CV_64F)
    throw InputError(std::string(what) + " image must be CV_32F or CV_64F");
  cv::Mat d;
  image.convertTo(d, CV_64F);
  return d;
}

void checkMask(const cv::Mat& mask, cv::Size size) {
  if (mask.empty()) return;
  if (mask.type() != CV_8UC1) throw InputError("similarity mask must be CV_8UC1");
  if (mask.size() != size) throw InputError("similarity mask size differs from the fixed image");
}

void checkMoving(const cv::Mat& moving, cv::Size size) {
  if (moving.size() != size)
    throw InputError("moving image is " + std::to_string(moving.cols) + "x" + std::to_string(moving.rows) +
                     ", the fixed image " + std::to_string(size.width) + "x" + std::to_string(size.height));
}

/// (H+1) x (W+1) integral image of a CV_64F image, accumulated in double.
cv::Mat integral(const cv::Mat& a) {
  cv::Mat s(a.rows + 1, a.cols + 1, CV_64F, cv::Scalar(0));
  for (int i = 0; i < a.rows; ++i) {
    const double* ar = a.ptr<double>(i);
    const double* up = s.ptr<double>(i);
    double* sr = s.ptr<double>(i + 1);
    double run = 0;
    for (int j = 0; j < a.cols; ++j) {
      run += ar[j];
      sr[j + 1] = up[j + 1] + run;
    }
  }
  return s;
}

/// Sum of the (2r+1)^2 patch with top-left pixel (i, j), from an integral image.
inline double boxSum(const cv::Mat& s, int i, int j, int side) {
  const double* top = s.ptr<double>(i);
  const double* bot = s.ptr<double>(i + side);
  return bot[j + side] - bot[j] - top[j + side] + top[j];
}

} // namespace

void smoothedSobel(const cv::Mat& image, cv::Mat& gx, cv::Mat& gy) {
  const cv::Mat d = toDouble(image, "similarity");
  cv::Mat smooth;
  cv::GaussianBlur(d, smooth, cv::Size(5, 5), 0, 0);
  cv::Sobel(smooth, gx, CV_64F, 1, 0, 3);
  cv::Sobel(smooth, gy, CV_64F, 0, 1, 3);
}

// ---------------------------------------------------------------- PatchGradNcc

const std::vector<std::string>& patchWeightingNames() {
  static const std::vector<std::string> names{"uniform", "signal"}; // Uniform, MovingSignal
  return names;
}

PatchGradNccOptions::PatchWeighting parsePatchWeighting(const std::string& name) {
  const auto& names = patchWeightingNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw InputError("patch weighting '" + name + "': expected uniform or signal");
  return PatchGradNccOptions::PatchWeighting(it - names.begin());
}

std::string patchWeightingName(PatchGradNccOptions::PatchWeighting weighting) {
  return patchWeightingNames().at(size_t(weighting));
}

PatchGradNcc::PatchGradNcc(const cv::Mat& fixed, const PatchGradNccOptions& options)
    : r_(options.patchRadius), threads_(options.threads), weighting_(options.weighting) {
  if (fixed.empty()) throw InputError("PGNCC: fixed image is empty");
  size_ = fixed.size();
  if (r_ < 1) throw InputError("PGNCC: patch radius must be >= 1");
  const int side = 2 * r_ + 1;
  if (side > size_.width || side > size_.height)
    throw InputError("PGNCC: patch side " + std::to_string(side) + " exceeds the image " + std::to_string(size_.width) +
                     "x" + std::to_string(size_.height));
  checkMask(options.mask, size_);

  const int pr = size_.height - 2 * r_, pc = size_.width - 2 * r_;
  const double n = double(side) * side;

  // Weights: fraction of used pixels per patch, skip <= 1e-6, normalise to sum 1.
  weights_ = cv::Mat(pr, pc, CV_64F, cv::Scalar(1.0));
  count_ = cv::Mat(pr, pc, CV_64F, cv::Scalar(n));
  const bool exclude = !options.mask.empty() && options.maskMode == PatchGradNccOptions::MaskMode::ExcludePixels;
  if (!options.mask.empty()) {
    cv::Mat used;
    cv::Mat(options.mask != 0).convertTo(used, CV_64F, 1.0 / 255.0);
    const cv::Mat s = integral(used);
    for (int i = 0; i < pr; ++i)
      for (int j = 0; j < pc; ++j) {
        const double k = boxSum(s, i, j, side);
        weights_.at<double>(i, j) = exclude && k < 3 ? 0.0 : k / n;
        if (exclude) count_.at<double>(i, j) = k;
      }
    if (exclude) used_ = used;
  }
  double total = 0;
  for (int i = 0; i < pr; ++i) {
    double* w = weights_.ptr<double>(i);
    for (int j = 0; j < pc; ++j) {
      if (std::abs(w[j]) <= kWeightSkip) w[j] = 0;
      total += w[j];
    }
  }
  if (!(total > 0)) throw InputError("PGNCC: the mask leaves no patch to compare");
  weights_ /= total;

  cv::Mat g[2];
  smoothedSobel(fixed, g[0], g[1]);
  for (int c = 0; c < 2; ++c) {
    centre_[c] = cv::mean(g[c])[0];
    Component& comp = comp_[c];
    comp.f = g[c] - centre_[c];
    if (!used_.empty()) comp.f = comp.f.mul(used_); // masked pixels add nothing to any sum
    const cv::Mat sf = integral(comp.f);
    const cv::Mat sff = integral(comp.f.mul(comp.f));
    const double flat = kFlatRelative * sff.at<double>(sff.rows - 1, sff.cols - 1);
    comp.meanF = cv::Mat(pr, pc, CV_64F);
    comp.sdFN = cv::Mat(pr, pc, CV_64F);
    for (int i = 0; i < pr; ++i)
      for (int j = 0; j < pc; ++j) {
        const double k = count_.at<double>(i, j);
        if (k < 2) { // skipped patch (weight 0)
          comp.meanF.at<double>(i, j) = 0;
          comp.sdFN.at<double>(i, j) = 0;
          continue;
        }
        const double s1 = boxSum(sf, i, j, side), s2 = boxSum(sff, i, j, side);
        const double mean = s1 / k;
        const double ss = s2 - s1 * mean; // sum of squared deviations
        comp.meanF.at<double>(i, j) = mean;
        comp.sdFN.at<double>(i, j) = ss <= flat ? 0.0 : std::max(std::sqrt(ss / (k - 1)), kSdClamp) * k;
      }
  }
}

void PatchGradNcc::gradients(const cv::Mat& moving, cv::Mat& gx, cv::Mat& gy) const {
  checkMoving(moving, size_);
  smoothedSobel(moving, gx, gy);
}

void PatchGradNcc::evaluate(const cv::Mat& mIn, int c, cv::Mat* out, std::vector<double>* rowSums,
                            std::vector<double>* rowWeights) const {
  const Component& comp = comp_[c];
  cv::Mat m = mIn - centre_[c];
  if (!used_.empty()) m = m.mul(used_);
  const cv::Mat sm = integral(m);
  const cv::Mat smm = integral(m.mul(m));
  const cv::Mat smf = integral(m.mul(comp.f));
  const int side = 2 * r_ + 1;
  const double flat = kFlatRelative * smm.at<double>(smm.rows - 1, smm.cols - 1);
  const int pr = weights_.rows, pc = weights_.cols;
  const bool bySignal = weighting_ == PatchGradNccOptions::PatchWeighting::MovingSignal;
  parallelFor(pr, threads_, [&](long b, long e) {
    for (long i = b; i < e; ++i) {
      const double* w = weights_.ptr<double>(int(i));
      const double* mf = comp.meanF.ptr<double>(int(i));
      const double* sdf = comp.sdFN.ptr<double>(int(i));
      const double* cnt = count_.ptr<double>(int(i));
      double* o = out ? out->ptr<double>(int(i)) : nullptr;
      double acc = 0, wsum = 0;
      for (int j = 0; j < pc; ++j) {
        if (w[j] == 0) {
          if (o) o[j] = std::numeric_limits<double>::quiet_NaN();
          continue;
        }
        const double s1 = boxSum(sm, int(i), j, side);
        const double s2 = boxSum(smm, int(i), j, side);
        const double s12 = boxSum(smf, int(i), j, side);
        const double n = cnt[j];
        const double ss = s2 - s1 * (s1 / n);
        double rho = 0, sdm = 0;
        if (ss > flat) {
          sdm = std::max(std::sqrt(ss / (n - 1)), kSdClamp);
          if (sdf[j] > 0) rho = (s12 - s1 * mf[j]) / (sdm * sdf[j]);
        }
        const double cost = 1.0 - rho;
        if (o) o[j] = cost;
        const double wj = bySignal ? w[j] * sdm : w[j];
        acc += wj * cost;
        wsum += wj;
      }
      if (rowSums) (*rowSums)[size_t(i)] = acc;
      if (rowWeights) (*rowWeights)[size_t(i)] = wsum;
    }
  });
}

double PatchGradNcc::cost(const cv::Mat& moving) const {
  cv::Mat g[2];
  gradients(moving, g[0], g[1]);
  double total = 0;
  std::vector<double> rows(size_t(weights_.rows)), rowWeights(rows.size());
  for (int c = 0; c < 2; ++c) {
    evaluate(g[c], c, nullptr, &rows, &rowWeights);
    double sum = 0, wsum = 0; // fixed order: independent of the thread count
    for (size_t i = 0; i < rows.size(); ++i) {
      sum += rows[i];
      wsum += rowWeights[i];
    }
    // Uniform: the weights sum to 1 (to rounding), so sum is C_c. MovingSignal: a moving
    // image without gradients anywhere has nothing to correlate, cost 1.
    total += weighting_ == PatchGradNccOptions::PatchWeighting::Uniform ? sum : wsum > 0 ? sum / wsum : 1.0;
  }
  return 0.5 * total;
}

cv::Mat PatchGradNcc::patchCosts(const cv::Mat& moving, int component) const {
  if (component != 0 && component != 1) throw InputError("PGNCC: component must be 0 (x) or 1 (y)");
  cv::Mat g[2];
  gradients(moving, g[0], g[1]);
  cv::Mat out(weights_.size(), CV_64F);
  evaluate(g[component], component, &out, nullptr, nullptr);
  return out;
}

// ---------------------------------------------------------------- whole-image NCC

double pearsonCorrelation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  CV_Assert(a.type() == CV_64F && b.type() == CV_64F && a.size() == b.size());
  double sa = 0, sb = 0;
  long count = 0;
  for (int i = 0; i < a.rows; ++i) {
    const double* ar = a.ptr<double>(i);
    const double* br = b.ptr<double>(i);
    const unsigned char* mr = mask.empty() ? nullptr : mask.ptr<unsigned char>(i);
    for (int j = 0; j < a.cols; ++j)
      if (!mr || mr[j]) {
        sa += ar[j];
        sb += br[j];
        ++count;
      }
  }
  if (count < 2) return 0;
  const double ma = sa / double(count), mb = sb / double(count);
  double saa = 0, sbb = 0, sab = 0;
  for (int i = 0; i < a.rows; ++i) {
    const double* ar = a.ptr<double>(i);
    const double* br = b.ptr<double>(i);
    const unsigned char* mr = mask.empty() ? nullptr : mask.ptr<unsigned char>(i);
    for (int j = 0; j < a.cols; ++j)
      if (!mr || mr[j]) {
        const double da = ar[j] - ma, db = br[j] - mb;
        saa += da * da;
        sbb += db * db;
        sab += da * db;
      }
  }
  // Constant (to rounding) on the used pixels: no correlation.
  if (saa == 0 || sbb == 0 || saa <= 1e-24 * double(count) * ma * ma || sbb <= 1e-24 * double(count) * mb * mb)
    return 0;
  return sab / std::sqrt(saa * sbb);
}

Ncc::Ncc(const cv::Mat& fixed, const NccOptions& options) {
  f_ = toDouble(fixed, "fixed");
  size_ = f_.size();
  checkMask(options.mask, size_);
  mask_ = options.mask;
  if (!mask_.empty() && cv::countNonZero(mask_) < 2) throw InputError("NCC: the mask leaves fewer than 2 pixels");
}

double Ncc::cost(const cv::Mat& moving) const {
  checkMoving(moving, size_);
  return 1.0 - pearsonCorrelation(toDouble(moving, "moving"), f_, mask_);
}

GradNcc::GradNcc(const cv::Mat& fixed, const NccOptions& options) {
  if (fixed.empty()) throw InputError("gradient NCC: fixed image is empty");
  size_ = fixed.size();
  checkMask(options.mask, size_);
  mask_ = options.mask;
  if (!mask_.empty() && cv::countNonZero(mask_) < 2)
    throw InputError("gradient NCC: the mask leaves fewer than 2 pixels");
  smoothedSobel(fixed, fx_, fy_);
}

double GradNcc::cost(const cv::Mat& moving) const {
  checkMoving(moving, size_);
  cv::Mat gx, gy;
  smoothedSobel(moving, gx, gy);
  return 0.5 * ((1.0 - pearsonCorrelation(gx, fx_, mask_)) + (1.0 - pearsonCorrelation(gy, fy_, mask_)));
}

} // namespace mtfn
