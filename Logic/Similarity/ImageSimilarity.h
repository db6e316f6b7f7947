#pragma once
// Image similarity costs for 2D/3D registration (Docs/Algorithms.md §8). Each metric is built
// once from the fixed image (the fluoroscopy image in the line-integral domain, at one
// level) and then evaluated on many moving images (DRRs of the same size and level).
// Every cost is minimised; 0 is a perfect match.
//
// Images: single channel, CV_32F or CV_64F (converted to double inside), rows = v,
// cols = u, all of one size. Mask: optional CV_8UC1 of that size; a pixel with mask != 0
// is *used* (the same convention as RayCastOptions::mask), mask == 0 marks pixels to
// ignore (collimator edge, overlays, removed fiducials).
//
// The interface is one virtual call per moving image; the per-pixel work is in plain
// loops inside each metric. cost() is const and thread-safe: several DRRs of one CMA-ES
// generation may be scored concurrently on one metric object.
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace mtfn {

class ImageSimilarity {
public:
  virtual ~ImageSimilarity() = default;
  /// Cost of a moving image against the fixed image (dimensionless, >= 0 in practice,
  /// <= 2). Throws InputError when the moving image's size or type does not fit.
  virtual double cost(const cv::Mat& moving) const = 0;
  virtual std::string name() const = 0;
  /// Size of the images this metric accepts.
  virtual cv::Size size() const = 0;
};

/// Smoothing and derivatives used by the gradient metrics, exactly as xreg: GaussianBlur
/// with a 5x5 kernel and sigma 0, then Sobel 3x3 d/du (gx) and d/dv (gy); OpenCV's default border (BORDER_REFLECT_101).
/// Output CV_64F. Exposed for tests and diagnostics.
/// Note: for odd sizes <= 7 and sigma <= 0, OpenCV's getGaussianKernel returns a fixed
/// table, not a sampled Gaussian; for size 5 that is the binomial 1/16 (1, 4, 6, 4, 1)
/// (sigma = 1 px), not the sigma = 0.3*((5-1)/2 - 1) + 0.8 = 1.1 px Gaussian that
/// Docs/Algorithms.md §8 derives from the sigma rule. What xreg computes is the table.
void smoothedSobel(const cv::Mat& image, cv::Mat& gx, cv::Mat& gy);

struct PatchGradNccOptions {
  /// Patch radius r, pixels: patches are (2r+1)^2 squares, stride 1, fully inside the
  /// image. xreg pelvis app: r = 5 at level 8, r = 10 at level 4.
  int patchRadius = 5;
  /// Optional CV_8UC1 mask (see file comment). A patch's weight is the fraction of its
  /// pixels with mask != 0; patches with weight <= 1e-6 are skipped.
  cv::Mat mask;
  /// How the mask enters a patch's NCC. ExcludePixels (default): the patch statistics use
  /// only its used pixels (N = their count, patches with fewer than 3 skipped), so what lies
  /// under the mask -- a fiducial in the fluoroscopy, nothing in a DRR rendered with the
  /// mask -- cannot enter any patch. WeightPatches: xreg's reading, the NCC of a weighted
  /// patch still uses all its pixels. The gradients of used pixels next to the mask still
  /// see masked pixels through the 5x5 smoothing and 3x3 Sobel (3 px): erode the used
  /// region by 3 px to keep those out too (FluoroCTRegistration does).
  enum class MaskMode { ExcludePixels, WeightPatches } maskMode = MaskMode::ExcludePixels;
  /// How patches are averaged. Uniform (Grupp et al., xreg): every patch counts alike (times
  /// its mask weight). MovingSignal: each patch also weighted by the moving image's gradient
  /// standard deviation sd_m there, so C = 1 - sum_p w_p cov_p / sd_f,p / sum_p w_p sd_m,p.
  /// Why: at clinical doses most patches hold only quantum noise in the fixed image; under
  /// uniform weights their NCC with the DRR's faint structure (normalised up by sd_m) is a
  /// random function of the pose as large as a bone edge's, and moves the optimum. The DRR is
  /// noise-free, so sd_m says where the anatomy gives the pose something to hold on to.
  enum class PatchWeighting { Uniform, MovingSignal } weighting = PatchWeighting::Uniform;
  int threads = 0; ///< 0 = all cores; the result does not depend on it (bit for bit)
};

/// The weightings' command-line names, in enum order: "uniform", "signal".
const std::vector<std::string>& patchWeightingNames();
/// One of patchWeightingNames(); InputError for another name.
PatchGradNccOptions::PatchWeighting parsePatchWeighting(const std::string& name);
std::string patchWeightingName(PatchGradNccOptions::PatchWeighting weighting);

/// Patch-based gradient NCC (PGNCC, Grupp et al. 2020, as in xreg; Docs/Algorithms.md §8).
/// For each stride-1 patch p and gradient component (gx, gy) with N = (2r+1)^2 pixels:
///   rho_p = sum_k ((m_k - mean_m)/sd_m) * ((f_k - mean_f)/(sd_f * N)),
/// sample standard deviations (divisor N - 1) clamped to >= 1e-6, cost c_p = 1 - rho_p
/// (so identical images give 1/N per patch), C = sum_p w_p c_p / sum_p w_p per component,
/// total 0.5 (C_x + C_y) (PatchWeighting::MovingSignal: see there). A patch whose moving (or fixed) gradients are constant has
/// rho = 0, cost 1 (its variance is treated as 0 when it is below rounding level of the
/// patch's mean square, so the O(1) sums never amplify rounding noise).
///
/// Patch sums come from integral images (double) of m, m^2 and m*f per component, so a
/// patch costs O(1) whatever r; the fixed image's per-patch means and deviations are
/// computed once in the constructor. Gradients are centred on the fixed image's global
/// gradient means before the sums are formed (NCC is invariant to that; it keeps the
/// integral images' rounding small).
class PatchGradNcc final : public ImageSimilarity {
public:
  /// Throws InputError for an empty or multi-channel fixed image, a radius < 1 or a patch
  /// larger than the image, a mask of the wrong type or size, or a mask that leaves no
  /// patch with weight > 1e-6.
  /// The 1e-6 skip threshold is applied to the raw weight (the unmasked fraction) before
  /// normalisation: applied after it, every patch of an image with more than 1e6 patches
  /// would be skipped. The two readings agree for the images registration uses.
  PatchGradNcc(const cv::Mat& fixed, const PatchGradNccOptions& options = {});
  double cost(const cv::Mat& moving) const override;
  std::string name() const override { return "pgncc"; }
  cv::Size size() const override { return size_; }

  /// Per-patch costs of one component (0 = gx, 1 = gy) as a CV_64F image of patch
  /// centres ((H - 2r) x (W - 2r), entry (i, j) = the patch centred at (r + j, r + i));
  /// skipped patches are NaN. For tests and diagnostics.
  cv::Mat patchCosts(const cv::Mat& moving, int component) const;
  /// Normalised patch weights (sum 1), the same layout (0 for skipped patches).
  const cv::Mat& patchWeights() const { return weights_; }
  int patchRadius() const { return r_; }

private:
  struct Component {
    cv::Mat f;     ///< centred fixed gradient, CV_64F
    cv::Mat meanF; ///< per patch, CV_64F (patch-centre layout)
    cv::Mat sdFN;  ///< per patch sd_f * N (clamped), CV_64F; 0 marks a flat fixed patch
  };
  /// The used-pixel indicator (CV_64F 0/1) when masked pixels are excluded, else empty.
  cv::Mat used_;
  /// Per patch: its number of pixels N (the used ones when excluding), CV_64F.
  cv::Mat count_;
  void gradients(const cv::Mat& moving, cv::Mat& gx, cv::Mat& gy) const;
  /// Per-patch cost of component c into out (patch-centre layout; NaN where skipped) and,
  /// per patch row, the weighted sum of costs into rowSums and the sum of the weights into
  /// rowWeights (either may be null).
  void evaluate(const cv::Mat& m, int c, cv::Mat* out, std::vector<double>* rowSums,
                std::vector<double>* rowWeights) const;

  cv::Size size_;
  int r_ = 5;
  int threads_ = 0;
  PatchGradNccOptions::PatchWeighting weighting_ = PatchGradNccOptions::PatchWeighting::Uniform;
  double centre_[2] = {0, 0}; ///< global means of the fixed gx, gy
  Component comp_[2];
  cv::Mat weights_; ///< CV_64F patch-centre layout, normalised to sum 1
};

struct NccOptions {
  cv::Mat mask; ///< optional CV_8UC1; only pixels with mask != 0 enter the sums
};

/// Whole-image NCC of the intensities: cost = 1 - rho, rho the Pearson correlation of the
/// used pixels (in [-1, 1]; a constant image gives rho = 0, cost 1).
class Ncc final : public ImageSimilarity {
public:
  Ncc(const cv::Mat& fixed, const NccOptions& options = {});
  double cost(const cv::Mat& moving) const override;
  std::string name() const override { return "ncc"; }
  cv::Size size() const override { return size_; }

private:
  cv::Size size_;
  cv::Mat f_;    ///< fixed, CV_64F
  cv::Mat mask_; ///< CV_8UC1 or empty
};

/// Whole-image gradient NCC: the same smoothing and Sobel as PatchGradNcc, one NCC over
/// the whole image per component, cost = 0.5 ((1 - rho_x) + (1 - rho_y)).
class GradNcc final : public ImageSimilarity {
public:
  GradNcc(const cv::Mat& fixed, const NccOptions& options = {});
  double cost(const cv::Mat& moving) const override;
  std::string name() const override { return "gradncc"; }
  cv::Size size() const override { return size_; }

private:
  cv::Size size_;
  cv::Mat fx_, fy_; ///< fixed gradients, CV_64F
  cv::Mat mask_;    ///< CV_8UC1 or empty
};

/// Pearson correlation of two CV_64F images over the pixels with mask != 0 (all when the
/// mask is empty); 0 when either is constant there. Shared by Ncc and the tests.
double pearsonCorrelation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = cv::Mat());

} // namespace mtfn
