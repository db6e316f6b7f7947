#pragma once
// Private to Logic/Detection: the inner loop of the detector's robust sphere fit
// (FiducialDetector.cxx, fitSphere), in float lanes, with the widest instruction set the
// CPU has chosen at run time (AVX2, else SSE2). The two differ only in the order of the
// float sums (results agree to ~1e-6 px), never with the thread count.
#include <cstddef>

namespace mtfn::sphere_fit {

/// The pixels of one fit (structure of arrays): offsets u, v (px) from the fit's reference
/// point, values above the background, `valid` 1 for a pixel and 0 for padding; `count`
/// is a multiple of kPad. `w` receives the robust weights of the last call.
struct Pixels {
  const float *u, *v, *val, *valid;
  float* w;
  size_t count;
};

/// Pixel arrays must be padded to a multiple of this (the widest lane count).
constexpr size_t kPad = 8;

/// Gauss-Newton normal equations of the sphere model A g(|x - c| / R) + plane at q = (cx,
/// cy, R, A, b0, bu, bv), g(t) = sqrt(1 - t^2 + e^2) - e inside the rim: the upper
/// triangle of H = J^T W J and g = J^T W r, with IRLS weights (Cauchy, or Tukey's
/// biweight when `tukey`) of the residuals times `ics` (1 / the weights' scale).
void normalEquations(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                     double g[7]);

/// The kernels themselves (normalEquations picks one).
void normalEquationsSSE2(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                         double g[7]);
void normalEquationsAVX2(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                         double g[7]);
bool avx2Available(); ///< built with the AVX2 kernel and running on a CPU that has AVX2

} // namespace mtfn::sphere_fit
