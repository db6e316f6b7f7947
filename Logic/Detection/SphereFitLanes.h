#pragma once
// Private to Logic/Detection: the body of sphere_fit::normalEquations for one lane type,
// included by the SSE2 and the AVX2 translation unit (SphereFitKernels*.cxx).
#include "Detection/FloatLanes.h"
#include "Detection/SphereFitKernels.h"

namespace mtfn {
namespace {

/// Outside the disc only the plane's three columns of J are non-zero, which the lanes
/// express by zero disc columns. Float sums of the ~1600 pixels are accurate to ~1e-5
/// relative, far below the noise's effect on the fit.
template <class V>
void normalEquationsLanes(const sphere_fit::Pixels& px, const double* q, double e, double ics, bool tukey,
                          double H[7][7], double g[7]) {
  const V cx = V::all(float(q[0])), cy = V::all(float(q[1])), iR2 = V::all(float(1 / (q[2] * q[2])));
  const V A = V::all(float(q[3])), b0 = V::all(float(q[4])), bu = V::all(float(q[5])), bv = V::all(float(q[6]));
  const V ic = V::all(float(ics)), fe = V::all(float(e)), fe2 = V::all(float(e * e)), one = V::all(1.0f),
          zero = V::all(0.0f);
  // dJ/d(cx, cy) and dJ/dR of A g(t), with d g / d t2 = -1 / (2 s):  A du / (R^2 s),
  // A dv / (R^2 s), A t2 / (R s).
  const V kc = V::all(float(q[3] / (q[2] * q[2]))), kr = V::all(float(q[3] / q[2]));
  V h[7][7], gs[7];
  for (int a = 0; a < 7; ++a) {
    gs[a] = zero;
    for (int b = a; b < 7; ++b) h[a][b] = zero;
  }
  for (size_t i = 0; i < px.count; i += V::lanes) {
    const V ou = V::load(px.u + i), ov = V::load(px.v + i);
    const V du = ou - cx, dv = ov - cy, t2 = (du * du + dv * dv) * iR2;
    // s = sqrt(1 - t2 + e^2) inside the disc (t2 < 1); the disc columns are 0 outside it.
    const V s = sqrt(max(one - t2 + fe2, fe2)), gv = whereLess(t2, one, s - fe);
    const V res = V::load(px.val + i) - (A * gv + b0 + bu * ou + bv * ov), r = res * ic, r2 = r * r;
    V wi, is;
    if (tukey) {
      const V m = max(one - r2, zero);
      wi = m * m;
      is = one / s;
    } else {
      // One division for both 1 / s and the Cauchy weight 1 / (1 + r^2): divisions are
      // the loop's slowest instructions.
      const V c = one + r2, d = one / (s * c);
      wi = s * d;
      is = c * d;
    }
    is = whereLess(t2, one, is);
    wi = wi * V::load(px.valid + i);
    wi.store(px.w + i);
    const V J[7] = {kc * du * is, kc * dv * is, kr * t2 * is, gv, one, ou, ov};
    // Unrolled, the 35 sums stay in registers or fixed stack slots.
    MTFN_UNROLL for (int a = 0; a < 7; ++a) {
      const V wa = wi * J[a];
      MTFN_UNROLL for (int b = 0; b < 7; ++b) if (b >= a) h[a][b] = h[a][b] + wa * J[b];
      gs[a] = gs[a] + wa * res;
    }
  }
  for (int a = 0; a < 7; ++a) {
    g[a] = gs[a].sum();
    for (int b = a; b < 7; ++b) H[a][b] = h[a][b].sum();
  }
}

} // namespace
} // namespace mtfn
