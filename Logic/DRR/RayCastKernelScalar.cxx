// Portable inner loop of the ray caster: one ray at a time, the reference the SIMD kernels
// are tested against and the fallback on CPUs without AVX2.
#include "DRR/RayCastKernels.h"

namespace mtfn::drr_detail {

void marchScalar(const KernelVolume& vol, const RayGroup& g, int lanes, float* sums) {
  const float* data = vol.data;
  const std::ptrdiff_t sj = vol.strideJ, sk = vol.strideK;
  for (int l = 0; l < lanes; ++l) {
    const float bx = g.bx[l], by = g.by[l], bz = g.bz[l];
    const float ix = g.ix[l], iy = g.iy[l], iz = g.iz[l];
    float sum = 0.0f;
    for (int t = g.tStart[l]; t < g.tEnd[l]; ++t) {
      const float tf = static_cast<float>(t);
      const float x = bx + tf * ix, y = by + tf * iy, z = bz + tf * iz;
      // Positions are >= 0 (caller's contract), so truncation is floor.
      const int xi = static_cast<int>(x), yi = static_cast<int>(y), zi = static_cast<int>(z);
      const float fx = x - static_cast<float>(xi), fy = y - static_cast<float>(yi), fz = z - static_cast<float>(zi);
      const float* p = data + (xi + yi * sj + zi * sk);
      const float c00 = p[0] + fx * (p[1] - p[0]);
      const float c10 = p[sj] + fx * (p[sj + 1] - p[sj]);
      const float c01 = p[sk] + fx * (p[sk + 1] - p[sk]);
      const float c11 = p[sk + sj] + fx * (p[sk + sj + 1] - p[sk + sj]);
      const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
      sum += c0 + fz * (c1 - c0);
    }
    sums[l] = sum;
  }
}

void marchPlanesScalar(const KernelVolume& vol, const PlaneStrides& s, const PlaneGroup& g, int lanes, float* sums) {
  const std::ptrdiff_t sb = s.strideB, sc = s.strideC;
  for (int l = 0; l < lanes; ++l) {
    float sum = 0.0f;
    for (int t = g.tStart[l]; t < g.tEnd[l]; ++t) {
      const float tf = static_cast<float>(t);
      const float b = g.bb[l] + tf * g.ib[l], c = g.bc[l] + tf * g.ic[l];
      const int bi = static_cast<int>(b), ci = static_cast<int>(c);
      const float fb = b - static_cast<float>(bi), fc = c - static_cast<float>(ci);
      const float* p = vol.data + (g.planeOffset0 + t * g.planeStep + bi * sb + ci * sc);
      const float c0 = p[0] + fb * (p[sb] - p[0]);
      const float c1 = p[sc] + fb * (p[sc + sb] - p[sc]);
      sum += c0 + fc * (c1 - c0);
    }
    sums[l] = sum;
  }
}

} // namespace mtfn::drr_detail
