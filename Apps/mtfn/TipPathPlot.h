#pragma once
// The tip-path plot of a navigation run (PNG through OpenCV's drawing; no plotting library
// is among the project's dependencies and a few lines and labels do not need one): the tip's
// CT coordinates over time as navigated (Eq. 2) and, with a truth, as simulated; and the 3D
// and 2D tip errors over time.
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace mtfn::cli {

struct TipPathSample {
  double t = 0;      ///< s since the run started
  Vec3 tip{0, 0, 0}; ///< Eq. 2 tip, CT LPS mm
  std::optional<Vec3> truth;
  std::optional<double> error3dMm, error2dMm; ///< set where the calibration was settled
};

/// The samples of a run for the plot in bounded memory: all of them up to kMax, then every
/// second one kept and every second one added after, and so on (the plot is 1200 px wide).
class TipPathDecimator {
public:
  static constexpr size_t kMax = 4096;
  void add(const TipPathSample& s) {
    if (count_++ % stride_ != 0) return;
    samples_.push_back(s);
    if (samples_.size() < kMax) return;
    for (size_t i = 0; 2 * i < samples_.size(); ++i) samples_[i] = samples_[2 * i];
    samples_.resize((samples_.size() + 1) / 2);
    stride_ *= 2;
  }
  const std::vector<TipPathSample>& samples() const { return samples_; }

private:
  std::vector<TipPathSample> samples_;
  size_t count_ = 0, stride_ = 1;
};

/// BGR, 8 bits, 1200 x 480: left the x, y, z traces (dots: navigated, lines: truth), right
/// the errors (mm; 2D at the detector). Empty samples: a blank plot with its titles.
cv::Mat drawTipPath(const std::vector<TipPathSample>& samples);

} // namespace mtfn::cli
