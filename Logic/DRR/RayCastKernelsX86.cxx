// SIMD inner loops of the ray caster for x86-64: 8 rays per AVX2 register, 16 per AVX-512
// register, one sample of every ray per iteration. Neighbours are fetched with masked
// gathers (inactive lanes fetch nothing and add 0); the two x-neighbours of a sample come
// in one 64-bit gather element and are split into "low" and "high" vectors afterwards.
// The functions carry their instruction set in a target attribute, so this file builds
// with the default flags and the caller picks a kernel at run time (cpuHasAVX2/512).
#include "DRR/RayCastKernels.h"

#include "Core/CpuFeatures.h"

#include <cstdint>
#include <initializer_list>

#if defined(__x86_64__) || defined(_M_X64)
#include <immintrin.h>
#define MTFN_DRR_X86 1
#endif

namespace mtfn::drr_detail {

#if MTFN_DRR_X86

bool cpuHasAVX2() { return cpuSupportsAVX2() && cpuSupportsFMA(); } // the kernel uses FMA

bool cpuHasAVX512() { return cpuSupportsAVX512F(); }

namespace {

// Software prefetch, this many samples ahead, of the cache lines the group's first and
// last lane will read (the lanes in between lie on the same or adjacent lines). When
// consecutive image rows share no voxel planes (level 4 of the paper's geometry through
// the full-resolution CT), every sample's voxels come from DRAM and the gathers wait for
// them; prefetching 16 samples ahead cut that DRR's time by 40 % on the 2-core target
// (Docs/Benchmarks-DRR.md), and costs nothing measurable when the volume is in cache.
constexpr int kPrefetchAhead = 16;

// The lanes' offsets may be garbage for inactive lanes: a prefetch never faults, and the
// address is formed as an integer so no out-of-range pointer is ever made.
inline void prefetch(const float* base, std::ptrdiff_t offset) {
  _mm_prefetch(
      reinterpret_cast<const char*>(reinterpret_cast<std::uintptr_t>(base) +
                                    static_cast<std::uintptr_t>(offset * static_cast<std::ptrdiff_t>(sizeof(float)))),
      _MM_HINT_T0);
}

// ------------------------------------------------------------------------------ AVX2
#define MTFN_AVX2 __attribute__((target("avx2,fma"), always_inline)) inline

// Lanes split for 64-bit gathers: half A holds lanes {0,1,4,5}, half B {2,3,6,7}, so that
// shuffle_ps(A, B, 0x88 / 0xDD) returns the low / high floats in natural lane order.
struct SplitAVX2 {
  __m128i ia, ib;
  __m256d ma, mb;
};

MTFN_AVX2 SplitAVX2 splitAVX2(__m256i offsets, __m256i active) {
  const __m256i order = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
  const __m256i o = _mm256_permutevar8x32_epi32(offsets, order);
  const __m256i m = _mm256_permutevar8x32_epi32(active, order);
  SplitAVX2 s;
  s.ia = _mm256_castsi256_si128(o);
  s.ib = _mm256_extracti128_si256(o, 1);
  s.ma = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_castsi256_si128(m)));
  s.mb = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_extracti128_si256(m, 1)));
  return s;
}

/// lo[l] = base[o_l], hi[l] = base[o_l + 1] for the active lanes, 0 elsewhere.
MTFN_AVX2 void pairsAVX2(const float* base, const SplitAVX2& s, __m256& lo, __m256& hi) {
  const double* b = reinterpret_cast<const double*>(base);
  const __m256d z = _mm256_setzero_pd();
  const __m256 a = _mm256_castpd_ps(_mm256_mask_i32gather_pd(z, b, s.ia, s.ma, 4));
  const __m256 c = _mm256_castpd_ps(_mm256_mask_i32gather_pd(z, b, s.ib, s.mb, 4));
  lo = _mm256_shuffle_ps(a, c, 0x88);
  hi = _mm256_shuffle_ps(a, c, 0xDD);
}

MTFN_AVX2 __m256 lerpAVX2(__m256 a, __m256 b, __m256 f) { return _mm256_fmadd_ps(f, _mm256_sub_ps(b, a), a); }

MTFN_AVX2 __m256i activeAVX2(__m256i ts, __m256i te, int t) {
  const __m256i tv = _mm256_set1_epi32(t);
  return _mm256_andnot_si256(_mm256_cmpgt_epi32(ts, tv), _mm256_cmpgt_epi32(te, tv));
}

// ---------------------------------------------------------------------------- AVX-512
#define MTFN_AVX512 __attribute__((target("avx512f"), always_inline)) inline

/// lo[l] = base[o_l], hi[l] = base[o_l + 1] for the active lanes, 0 elsewhere. (The
/// index halves are taken with zero-masked extracts for the reason given at truncAVX512.)
MTFN_AVX512 void pairsAVX512(const float* base, __m512i o, __mmask16 active, __m512& lo, __m512& hi) {
  const double* b = reinterpret_cast<const double*>(base);
  const __m512d z = _mm512_setzero_pd();
  const __m512 a = _mm512_castpd_ps(
      _mm512_mask_i32gather_pd(z, static_cast<__mmask8>(active), _mm512_maskz_extracti64x4_epi64(0xFF, o, 0), b, 4));
  const __m512 c = _mm512_castpd_ps(_mm512_mask_i32gather_pd(z, static_cast<__mmask8>(active >> 8),
                                                             _mm512_maskz_extracti64x4_epi64(0xFF, o, 1), b, 4));
  const __m512i evens = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odds = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  lo = _mm512_permutex2var_ps(a, evens, c);
  hi = _mm512_permutex2var_ps(a, odds, c);
}

MTFN_AVX512 __m512 lerpAVX512(__m512 a, __m512 b, __m512 f) { return _mm512_fmadd_ps(f, _mm512_sub_ps(b, a), a); }

// The zero-masked conversions equal the plain ones (all lanes kept); GCC 12 warns about
// the undefined pass-through operand of the unmasked intrinsics.
MTFN_AVX512 __m512i truncAVX512(__m512 x) { return _mm512_maskz_cvttps_epi32(0xFFFF, x); }
MTFN_AVX512 __m512 fracAVX512(__m512 x, __m512i xi) { return _mm512_sub_ps(x, _mm512_maskz_cvtepi32_ps(0xFFFF, xi)); }

} // namespace

__attribute__((target("avx2,fma"))) void marchAVX2(const KernelVolume& vol, const RayGroup& g, float* sums) {
  const int sj = static_cast<int>(vol.strideJ), sk = static_cast<int>(vol.strideK);
  const float *r00 = vol.data, *r10 = r00 + sj, *r01 = r00 + sk, *r11 = r01 + sj;
  const __m256i vsj = _mm256_set1_epi32(sj), vsk = _mm256_set1_epi32(sk);
  const __m256 bx = _mm256_load_ps(g.bx), by = _mm256_load_ps(g.by), bz = _mm256_load_ps(g.bz);
  const __m256 ix = _mm256_load_ps(g.ix), iy = _mm256_load_ps(g.iy), iz = _mm256_load_ps(g.iz);
  const __m256i ts = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.tStart));
  const __m256i te = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.tEnd));
  __m256 acc = _mm256_setzero_ps();
  for (int t = 0; t < g.tMax; ++t) {
    const __m256i active = activeAVX2(ts, te, t);
    const __m256 tf = _mm256_set1_ps(static_cast<float>(t));
    const __m256 x = _mm256_fmadd_ps(tf, ix, bx), y = _mm256_fmadd_ps(tf, iy, by), z = _mm256_fmadd_ps(tf, iz, bz);
    const __m256i xi = _mm256_cvttps_epi32(x), yi = _mm256_cvttps_epi32(y), zi = _mm256_cvttps_epi32(z);
    const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(xi));
    const __m256 fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(yi));
    const __m256 fz = _mm256_sub_ps(z, _mm256_cvtepi32_ps(zi));
    const __m256i o = _mm256_add_epi32(xi, _mm256_add_epi32(_mm256_mullo_epi32(yi, vsj), _mm256_mullo_epi32(zi, vsk)));
    {
      const __m256 tp = _mm256_set1_ps(static_cast<float>(t + kPrefetchAhead));
      const __m256i op =
          _mm256_add_epi32(_mm256_cvttps_epi32(_mm256_fmadd_ps(tp, ix, bx)),
                           _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvttps_epi32(_mm256_fmadd_ps(tp, iy, by)), vsj),
                                            _mm256_mullo_epi32(_mm256_cvttps_epi32(_mm256_fmadd_ps(tp, iz, bz)), vsk)));
      const int first = _mm256_extract_epi32(op, 0), last = _mm256_extract_epi32(op, 7);
      for (const float* r : {r00, r10, r01, r11}) {
        prefetch(r, first);
        prefetch(r, last);
      }
    }
    const SplitAVX2 s = splitAVX2(o, active);
    __m256 v000, v100, v010, v110, v001, v101, v011, v111;
    pairsAVX2(r00, s, v000, v100);
    pairsAVX2(r10, s, v010, v110);
    pairsAVX2(r01, s, v001, v101);
    pairsAVX2(r11, s, v011, v111);
    const __m256 c0 = lerpAVX2(lerpAVX2(v000, v100, fx), lerpAVX2(v010, v110, fx), fy);
    const __m256 c1 = lerpAVX2(lerpAVX2(v001, v101, fx), lerpAVX2(v011, v111, fx), fy);
    acc = _mm256_add_ps(acc, lerpAVX2(c0, c1, fz));
  }
  _mm256_storeu_ps(sums, acc);
}

__attribute__((target("avx2,fma"))) void marchPlanesAVX2(const KernelVolume& vol, const PlaneStrides& st,
                                                         const PlaneGroup& g, float* sums) {
  const int sb = static_cast<int>(st.strideB), sc = static_cast<int>(st.strideC);
  const __m256i vsb = _mm256_set1_epi32(sb), vsc = _mm256_set1_epi32(sc);
  const __m256 bb = _mm256_load_ps(g.bb), bc = _mm256_load_ps(g.bc);
  const __m256 ib = _mm256_load_ps(g.ib), ic = _mm256_load_ps(g.ic);
  const __m256i ts = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.tStart));
  const __m256i te = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.tEnd));
  const __m256 zero = _mm256_setzero_ps();
  __m256 acc = zero;
  for (int t = 0; t < g.tMax; ++t) {
    const float* plane = vol.data + (g.planeOffset0 + t * g.planeStep);
    const __m256i active = activeAVX2(ts, te, t);
    const __m256 tf = _mm256_set1_ps(static_cast<float>(t));
    const __m256 b = _mm256_fmadd_ps(tf, ib, bb), c = _mm256_fmadd_ps(tf, ic, bc);
    const __m256i bi = _mm256_cvttps_epi32(b), ci = _mm256_cvttps_epi32(c);
    const __m256 fb = _mm256_sub_ps(b, _mm256_cvtepi32_ps(bi));
    const __m256 fc = _mm256_sub_ps(c, _mm256_cvtepi32_ps(ci));
    {
      const __m256 tp = _mm256_set1_ps(static_cast<float>(t + kPrefetchAhead));
      const __m256i op = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvttps_epi32(_mm256_fmadd_ps(tp, ib, bb)), vsb),
                                          _mm256_mullo_epi32(_mm256_cvttps_epi32(_mm256_fmadd_ps(tp, ic, bc)), vsc));
      const std::ptrdiff_t ahead = kPrefetchAhead * g.planeStep;
      const int first = _mm256_extract_epi32(op, 0), last = _mm256_extract_epi32(op, 7);
      prefetch(plane, ahead + first);
      prefetch(plane, ahead + first + sc);
      prefetch(plane, ahead + last);
      prefetch(plane, ahead + last + sc);
    }
    __m256 v00, v10, v01, v11;
    if (st.bIsX) {
      const SplitAVX2 s = splitAVX2(_mm256_add_epi32(bi, _mm256_mullo_epi32(ci, vsc)), active);
      pairsAVX2(plane, s, v00, v10);
      pairsAVX2(plane + sc, s, v01, v11);
    } else {
      const __m256i o = _mm256_add_epi32(_mm256_mullo_epi32(bi, vsb), _mm256_mullo_epi32(ci, vsc));
      const __m256 m = _mm256_castsi256_ps(active);
      v00 = _mm256_mask_i32gather_ps(zero, plane, o, m, 4);
      v10 = _mm256_mask_i32gather_ps(zero, plane + sb, o, m, 4);
      v01 = _mm256_mask_i32gather_ps(zero, plane + sc, o, m, 4);
      v11 = _mm256_mask_i32gather_ps(zero, plane + sb + sc, o, m, 4);
    }
    acc = _mm256_add_ps(acc, lerpAVX2(lerpAVX2(v00, v10, fb), lerpAVX2(v01, v11, fb), fc));
  }
  _mm256_storeu_ps(sums, acc);
}

__attribute__((target("avx512f"))) void marchAVX512(const KernelVolume& vol, const RayGroup& g, float* sums) {
  const int sj = static_cast<int>(vol.strideJ), sk = static_cast<int>(vol.strideK);
  const float *r00 = vol.data, *r10 = r00 + sj, *r01 = r00 + sk, *r11 = r01 + sj;
  const __m512i vsj = _mm512_set1_epi32(sj), vsk = _mm512_set1_epi32(sk);
  const __m512 bx = _mm512_load_ps(g.bx), by = _mm512_load_ps(g.by), bz = _mm512_load_ps(g.bz);
  const __m512 ix = _mm512_load_ps(g.ix), iy = _mm512_load_ps(g.iy), iz = _mm512_load_ps(g.iz);
  const __m512i ts = _mm512_load_si512(g.tStart), te = _mm512_load_si512(g.tEnd);
  __m512 acc = _mm512_setzero_ps();
  for (int t = 0; t < g.tMax; ++t) {
    const __m512i tv = _mm512_set1_epi32(t);
    const __mmask16 active = _mm512_cmple_epi32_mask(ts, tv) & _mm512_cmpgt_epi32_mask(te, tv);
    const __m512 tf = _mm512_set1_ps(static_cast<float>(t));
    const __m512 x = _mm512_fmadd_ps(tf, ix, bx), y = _mm512_fmadd_ps(tf, iy, by), z = _mm512_fmadd_ps(tf, iz, bz);
    const __m512i xi = truncAVX512(x), yi = truncAVX512(y), zi = truncAVX512(z);
    const __m512 fx = fracAVX512(x, xi), fy = fracAVX512(y, yi), fz = fracAVX512(z, zi);
    const __m512i o = _mm512_add_epi32(xi, _mm512_add_epi32(_mm512_mullo_epi32(yi, vsj), _mm512_mullo_epi32(zi, vsk)));
    {
      const __m512 tp = _mm512_set1_ps(static_cast<float>(t + kPrefetchAhead));
      const __m512i op =
          _mm512_add_epi32(truncAVX512(_mm512_fmadd_ps(tp, ix, bx)),
                           _mm512_add_epi32(_mm512_mullo_epi32(truncAVX512(_mm512_fmadd_ps(tp, iy, by)), vsj),
                                            _mm512_mullo_epi32(truncAVX512(_mm512_fmadd_ps(tp, iz, bz)), vsk)));
      alignas(64) int lanes[16];
      _mm512_store_si512(lanes, op);
      for (const float* r : {r00, r10, r01, r11}) {
        prefetch(r, lanes[0]);
        prefetch(r, lanes[15]);
      }
    }
    __m512 v000, v100, v010, v110, v001, v101, v011, v111;
    pairsAVX512(r00, o, active, v000, v100);
    pairsAVX512(r10, o, active, v010, v110);
    pairsAVX512(r01, o, active, v001, v101);
    pairsAVX512(r11, o, active, v011, v111);
    const __m512 c0 = lerpAVX512(lerpAVX512(v000, v100, fx), lerpAVX512(v010, v110, fx), fy);
    const __m512 c1 = lerpAVX512(lerpAVX512(v001, v101, fx), lerpAVX512(v011, v111, fx), fy);
    acc = _mm512_add_ps(acc, lerpAVX512(c0, c1, fz));
  }
  _mm512_storeu_ps(sums, acc);
}

__attribute__((target("avx512f"))) void marchPlanesAVX512(const KernelVolume& vol, const PlaneStrides& st,
                                                          const PlaneGroup& g, float* sums) {
  const int sb = static_cast<int>(st.strideB), sc = static_cast<int>(st.strideC);
  const __m512i vsb = _mm512_set1_epi32(sb), vsc = _mm512_set1_epi32(sc);
  const __m512 bb = _mm512_load_ps(g.bb), bc = _mm512_load_ps(g.bc);
  const __m512 ib = _mm512_load_ps(g.ib), ic = _mm512_load_ps(g.ic);
  const __m512i ts = _mm512_load_si512(g.tStart), te = _mm512_load_si512(g.tEnd);
  const __m512 zero = _mm512_setzero_ps();
  __m512 acc = zero;
  for (int t = 0; t < g.tMax; ++t) {
    const float* plane = vol.data + (g.planeOffset0 + t * g.planeStep);
    const __m512i tv = _mm512_set1_epi32(t);
    const __mmask16 active = _mm512_cmple_epi32_mask(ts, tv) & _mm512_cmpgt_epi32_mask(te, tv);
    const __m512 tf = _mm512_set1_ps(static_cast<float>(t));
    const __m512 b = _mm512_fmadd_ps(tf, ib, bb), c = _mm512_fmadd_ps(tf, ic, bc);
    const __m512i bi = truncAVX512(b), ci = truncAVX512(c);
    const __m512 fb = fracAVX512(b, bi), fc = fracAVX512(c, ci);
    {
      const __m512 tp = _mm512_set1_ps(static_cast<float>(t + kPrefetchAhead));
      const __m512i op = _mm512_add_epi32(_mm512_mullo_epi32(truncAVX512(_mm512_fmadd_ps(tp, ib, bb)), vsb),
                                          _mm512_mullo_epi32(truncAVX512(_mm512_fmadd_ps(tp, ic, bc)), vsc));
      alignas(64) int lanes[16];
      _mm512_store_si512(lanes, op);
      const std::ptrdiff_t ahead = kPrefetchAhead * g.planeStep;
      prefetch(plane, ahead + lanes[0]);
      prefetch(plane, ahead + lanes[0] + sc);
      prefetch(plane, ahead + lanes[15]);
      prefetch(plane, ahead + lanes[15] + sc);
    }
    __m512 v00, v10, v01, v11;
    if (st.bIsX) {
      const __m512i o = _mm512_add_epi32(bi, _mm512_mullo_epi32(ci, vsc));
      pairsAVX512(plane, o, active, v00, v10);
      pairsAVX512(plane + sc, o, active, v01, v11);
    } else {
      const __m512i o = _mm512_add_epi32(_mm512_mullo_epi32(bi, vsb), _mm512_mullo_epi32(ci, vsc));
      v00 = _mm512_mask_i32gather_ps(zero, active, o, plane, 4);
      v10 = _mm512_mask_i32gather_ps(zero, active, o, plane + sb, 4);
      v01 = _mm512_mask_i32gather_ps(zero, active, o, plane + sc, 4);
      v11 = _mm512_mask_i32gather_ps(zero, active, o, plane + sb + sc, 4);
    }
    acc = _mm512_add_ps(acc, lerpAVX512(lerpAVX512(v00, v10, fb), lerpAVX512(v01, v11, fb), fc));
  }
  _mm512_storeu_ps(sums, acc);
}

#else

bool cpuHasAVX2() { return false; }
bool cpuHasAVX512() { return false; }
// Never called: RayCaster only dispatches to kernels the CPU reports.
void marchAVX2(const KernelVolume& v, const RayGroup& g, float* s) { marchScalar(v, g, 8, s); }
void marchAVX512(const KernelVolume& v, const RayGroup& g, float* s) { marchScalar(v, g, 16, s); }
void marchPlanesAVX2(const KernelVolume& v, const PlaneStrides& st, const PlaneGroup& g, float* s) {
  marchPlanesScalar(v, st, g, 8, s);
}
void marchPlanesAVX512(const KernelVolume& v, const PlaneStrides& st, const PlaneGroup& g, float* s) {
  marchPlanesScalar(v, st, g, 16, s);
}

#endif

} // namespace mtfn::drr_detail
