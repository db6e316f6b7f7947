// The AVX2 sphere-fit kernel: this file alone is compiled with -mavx2 (Logic/CMakeLists.txt,
// x86-64 with GCC or Clang, which defines MTFN_SPHERE_FIT_AVX2), and is only called after
// a CPU check (sphere_fit::avx2Available). Eight lanes: ~1.7x the SSE2 kernel.
#include "Detection/SphereFitKernels.h"

#if MTFN_SPHERE_FIT_AVX2
#include "Detection/SphereFitLanes.h"

namespace mtfn::sphere_fit {

void normalEquationsAVX2(const Pixels& px, const double q[7], double e, double ics, bool tukey, double H[7][7],
                         double g[7]) {
  normalEquationsLanes<F8>(px, q, e, ics, tukey, H, g);
}

} // namespace mtfn::sphere_fit
#endif
