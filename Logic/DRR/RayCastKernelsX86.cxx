// SIMD inner loops of the ray caster for x86-64: 8 rays per AVX2 register, 16 per AVX-512
// register, one trilinear sample of every ray per iteration, the 8 neighbours fetched with
// masked gathers (inactive lanes fetch nothing and add 0). The functions carry their
// instruction set in a target attribute, so this file builds with the default flags and
// the caller picks a kernel at run time (cpuHasAVX2/cpuHasAVX512).
#include "DRR/RayCastKernels.h"

#if defined(__x86_64__) || defined(_M_X64)
#include <immintrin.h>
#define MTFN_DRR_X86 1
#endif

namespace mtfn::drr_detail {

#if MTFN_DRR_X86

bool cpuHasAVX2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

bool cpuHasAVX512() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f");
}

__attribute__((target("avx2,fma"))) void marchAVX2(const KernelVolume& vol, const RayGroup& g, float* sums) {
  const int sj = static_cast<int>(vol.strideJ), sk = static_cast<int>(vol.strideK);
  const float* d000 = vol.data;
  const float *d100 = d000 + 1, *d010 = d000 + sj, *d110 = d010 + 1;
  const float *d001 = d000 + sk, *d101 = d001 + 1, *d011 = d001 + sj, *d111 = d011 + 1;
  const __m256i vsj = _mm256_set1_epi32(sj), vsk = _mm256_set1_epi32(sk);
  const __m256 bx = _mm256_load_ps(g.bx), by = _mm256_load_ps(g.by), bz = _mm256_load_ps(g.bz);
  const __m256 ix = _mm256_load_ps(g.ix), iy = _mm256_load_ps(g.iy), iz = _mm256_load_ps(g.iz);
  const __m256i ts = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.tStart));
  const __m256i te = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.tEnd));
  const __m256 zero = _mm256_setzero_ps();
  __m256 acc = zero;
  for (int t = g.tMin; t < g.tMax; ++t) {
    const __m256i tv = _mm256_set1_epi32(t);
    const __m256 active =
        _mm256_castsi256_ps(_mm256_andnot_si256(_mm256_cmpgt_epi32(ts, tv), _mm256_cmpgt_epi32(te, tv)));
    const __m256 tf = _mm256_set1_ps(static_cast<float>(t));
    const __m256 x = _mm256_fmadd_ps(tf, ix, bx), y = _mm256_fmadd_ps(tf, iy, by), z = _mm256_fmadd_ps(tf, iz, bz);
    const __m256i xi = _mm256_cvttps_epi32(x), yi = _mm256_cvttps_epi32(y), zi = _mm256_cvttps_epi32(z);
    const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(xi));
    const __m256 fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(yi));
    const __m256 fz = _mm256_sub_ps(z, _mm256_cvtepi32_ps(zi));
    const __m256i o =
        _mm256_add_epi32(xi, _mm256_add_epi32(_mm256_mullo_epi32(yi, vsj), _mm256_mullo_epi32(zi, vsk)));
    const __m256 v000 = _mm256_mask_i32gather_ps(zero, d000, o, active, 4);
    const __m256 v100 = _mm256_mask_i32gather_ps(zero, d100, o, active, 4);
    const __m256 v010 = _mm256_mask_i32gather_ps(zero, d010, o, active, 4);
    const __m256 v110 = _mm256_mask_i32gather_ps(zero, d110, o, active, 4);
    const __m256 v001 = _mm256_mask_i32gather_ps(zero, d001, o, active, 4);
    const __m256 v101 = _mm256_mask_i32gather_ps(zero, d101, o, active, 4);
    const __m256 v011 = _mm256_mask_i32gather_ps(zero, d011, o, active, 4);
    const __m256 v111 = _mm256_mask_i32gather_ps(zero, d111, o, active, 4);
    const __m256 c00 = _mm256_fmadd_ps(fx, _mm256_sub_ps(v100, v000), v000);
    const __m256 c10 = _mm256_fmadd_ps(fx, _mm256_sub_ps(v110, v010), v010);
    const __m256 c01 = _mm256_fmadd_ps(fx, _mm256_sub_ps(v101, v001), v001);
    const __m256 c11 = _mm256_fmadd_ps(fx, _mm256_sub_ps(v111, v011), v011);
    const __m256 c0 = _mm256_fmadd_ps(fy, _mm256_sub_ps(c10, c00), c00);
    const __m256 c1 = _mm256_fmadd_ps(fy, _mm256_sub_ps(c11, c01), c01);
    acc = _mm256_add_ps(acc, _mm256_fmadd_ps(fz, _mm256_sub_ps(c1, c0), c0));
  }
  _mm256_storeu_ps(sums, acc);
}

__attribute__((target("avx512f"))) void marchAVX512(const KernelVolume& vol, const RayGroup& g, float* sums) {
  const int sj = static_cast<int>(vol.strideJ), sk = static_cast<int>(vol.strideK);
  const float* d000 = vol.data;
  const float *d100 = d000 + 1, *d010 = d000 + sj, *d110 = d010 + 1;
  const float *d001 = d000 + sk, *d101 = d001 + 1, *d011 = d001 + sj, *d111 = d011 + 1;
  const __m512i vsj = _mm512_set1_epi32(sj), vsk = _mm512_set1_epi32(sk);
  const __m512 bx = _mm512_load_ps(g.bx), by = _mm512_load_ps(g.by), bz = _mm512_load_ps(g.bz);
  const __m512 ix = _mm512_load_ps(g.ix), iy = _mm512_load_ps(g.iy), iz = _mm512_load_ps(g.iz);
  const __m512i ts = _mm512_load_si512(g.tStart), te = _mm512_load_si512(g.tEnd);
  const __m512 zero = _mm512_setzero_ps();
  __m512 acc = zero;
  for (int t = g.tMin; t < g.tMax; ++t) {
    const __m512i tv = _mm512_set1_epi32(t);
    const __mmask16 active = _mm512_cmple_epi32_mask(ts, tv) & _mm512_cmpgt_epi32_mask(te, tv);
    const __m512 tf = _mm512_set1_ps(static_cast<float>(t));
    const __m512 x = _mm512_fmadd_ps(tf, ix, bx), y = _mm512_fmadd_ps(tf, iy, by), z = _mm512_fmadd_ps(tf, iz, bz);
    // The zero-masked forms of the conversions are the plain ones (all lanes kept); GCC 12
    // warns about the undefined pass-through operand of the unmasked intrinsics.
    const __mmask16 all = 0xFFFF;
    const __m512i xi = _mm512_maskz_cvttps_epi32(all, x), yi = _mm512_maskz_cvttps_epi32(all, y),
                  zi = _mm512_maskz_cvttps_epi32(all, z);
    const __m512 fx = _mm512_sub_ps(x, _mm512_maskz_cvtepi32_ps(all, xi));
    const __m512 fy = _mm512_sub_ps(y, _mm512_maskz_cvtepi32_ps(all, yi));
    const __m512 fz = _mm512_sub_ps(z, _mm512_maskz_cvtepi32_ps(all, zi));
    const __m512i o =
        _mm512_add_epi32(xi, _mm512_add_epi32(_mm512_mullo_epi32(yi, vsj), _mm512_mullo_epi32(zi, vsk)));
    const __m512 v000 = _mm512_mask_i32gather_ps(zero, active, o, d000, 4);
    const __m512 v100 = _mm512_mask_i32gather_ps(zero, active, o, d100, 4);
    const __m512 v010 = _mm512_mask_i32gather_ps(zero, active, o, d010, 4);
    const __m512 v110 = _mm512_mask_i32gather_ps(zero, active, o, d110, 4);
    const __m512 v001 = _mm512_mask_i32gather_ps(zero, active, o, d001, 4);
    const __m512 v101 = _mm512_mask_i32gather_ps(zero, active, o, d101, 4);
    const __m512 v011 = _mm512_mask_i32gather_ps(zero, active, o, d011, 4);
    const __m512 v111 = _mm512_mask_i32gather_ps(zero, active, o, d111, 4);
    const __m512 c00 = _mm512_fmadd_ps(fx, _mm512_sub_ps(v100, v000), v000);
    const __m512 c10 = _mm512_fmadd_ps(fx, _mm512_sub_ps(v110, v010), v010);
    const __m512 c01 = _mm512_fmadd_ps(fx, _mm512_sub_ps(v101, v001), v001);
    const __m512 c11 = _mm512_fmadd_ps(fx, _mm512_sub_ps(v111, v011), v011);
    const __m512 c0 = _mm512_fmadd_ps(fy, _mm512_sub_ps(c10, c00), c00);
    const __m512 c1 = _mm512_fmadd_ps(fy, _mm512_sub_ps(c11, c01), c01);
    acc = _mm512_add_ps(acc, _mm512_fmadd_ps(fz, _mm512_sub_ps(c1, c0), c0));
  }
  _mm512_storeu_ps(sums, acc);
}

#else

bool cpuHasAVX2() { return false; }
bool cpuHasAVX512() { return false; }
// Never called: RayCaster only dispatches to kernels the CPU reports.
void marchAVX2(const KernelVolume& vol, const RayGroup& g, float* sums) { marchScalar(vol, g, 8, sums); }
void marchAVX512(const KernelVolume& vol, const RayGroup& g, float* sums) { marchScalar(vol, g, 16, sums); }

#endif

} // namespace mtfn::drr_detail
