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

/// BGR, 8 bits, 1200 x 480: left the x, y, z traces (dots: navigated, lines: truth), right
/// the errors (mm; 2D at the detector). Empty samples: a blank plot with its titles.
cv::Mat drawTipPath(const std::vector<TipPathSample>& samples);

} // namespace mtfn::cli
