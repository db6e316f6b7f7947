#pragma once
// One fiducial sphere's contribution to a line-integral image, as a physical model: the
// blurred chord profile (SphereProfile.h) scaled by the sphere's attenuation, fitted by
// robust least squares to the image around a detected or predicted centre. Subtracting
// the fitted model keeps the anatomy under the sphere (it only adds in this domain),
// which inpainting cannot.
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

namespace mtfn {

/// A projected sphere in image pixels (full resolution, pixel centres at integers).
struct SphereModel {
  Vec2 centre{0, 0};   ///< px
  double radiusPx = 0; ///< apparent radius
  /// Gaussian blur of the projection (px), the pixel's own box included (variance 1/12 px^2).
  double sigmaPx = 0.6;
  /// Line integral per pixel of chord: the peak is amplitude * 2 radiusPx (= mu D for a
  /// sphere of diameter D mm and attenuation mu /mm).
  double amplitude = 0;
  double peak() const { return amplitude * 2 * radiusPx; }
  /// Line integral of the model at pixel (u, v).
  double at(double u, double v) const;
  /// Radius (px) beyond which the model is below 1e-9 of its peak.
  double reachPx() const { return radiusPx + 6 * sigmaPx + 1; }
};

struct SphereFitOptions {
  /// Fit the blur too (else sigmaPx stays as given). Only where the quantum noise is well
  /// below the sphere's contrast: behind a torso at 2000 photons (noise ~ the contrast)
  /// a free blur trades against the radius and the centre.
  bool fitSigma = false;
  /// Prior on the radius: sigma as a fraction of the start's (the seeds' sizes come from
  /// the geometry or the detector's median); <= 0: none.
  double radiusPrior = 0.03;
  /// Prior on the centre (px): a detector's or a pose's centre is already good to about a
  /// pixel, and behind dense anatomy the noise alone moves a free fit further; <= 0: none.
  double centrePriorPx = 1.0;
  int iterations = 12;
  /// Window radius: reachPx() + this margin, for the background plane.
  double marginPx = 4;
};

struct SphereFit {
  SphereModel model;
  double noise = 0;       ///< robust sigma of the fit's residuals (line integral)
  double rmsInside = 0;   ///< RMS residual inside the sphere's disc (line integral)
  bool converged = false; ///< false: left the window, vanished or did not settle
};

/// Fit centre, radius, amplitude (and sigma) with a local background plane to the image
/// around `start` by Gauss-Newton with Tukey weights (steps of anatomy crossing the window
/// are outliers of the plane). `image` is CV_32F; the window may reach past its edges
/// (a sphere at the border is fitted on its visible part).
SphereFit fitSphereModel(const cv::Mat& image, const SphereModel& start, const SphereFitOptions& options = {});

/// Add scale x the model to `image` (CV_32F) over its reach.
void addSphereModel(cv::Mat& image, const SphereModel& model, double scale = 1.0);

} // namespace mtfn
