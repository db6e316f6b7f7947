#include "Detection/SphereFitKernels.h"

#include "Core/CpuFeatures.h"
#include "Detection/SphereFitLanes.h"

namespace mtfn::sphere_fit {

void normalEquationsSSE2(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                         double g[7]) {
  normalEquationsLanes<F4>(px, q, e, ics, tukey, H, g);
}

#if !MTFN_SPHERE_FIT_AVX2
void normalEquationsAVX2(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                         double g[7]) {
  normalEquationsSSE2(px, q, e, ics, tukey, H, g); // not built: never chosen
}
#endif

bool avx2Available() {
#if MTFN_SPHERE_FIT_AVX2
  static const bool has = cpuSupportsAVX2();
  return has;
#else
  return false;
#endif
}

void normalEquations(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                     double g[7]) {
  if (avx2Available()) normalEquationsAVX2(px, q, e, ics, tukey, H, g);
  else normalEquationsSSE2(px, q, e, ics, tukey, H, g);
}

} // namespace mtfn::sphere_fit
