#pragma once
// Private to Logic/Detection: float lane types for the detector's pixel loops. F4 is four
// lanes: SSE2 on x86-64 (its baseline, so it needs no run-time dispatch), plain arrays
// elsewhere. F8 is eight AVX2 lanes and exists only in translation units compiled with
// AVX2 enabled (SphereFitKernelsAVX2.cxx), which are called after a CPU check.
// Everything is in an unnamed namespace: a translation unit built with AVX2 must not lend
// its copies of these inline functions to one that runs on any x86-64 CPU.
// Only IEEE-exact operations (add, mul, div, sqrt, max, masks), so F4's two forms agree.
#include <algorithm>
#include <cmath>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#define MTFN_LANES_SSE2 1
#endif
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#if defined(__GNUC__)
#define MTFN_UNROLL _Pragma("GCC unroll 8")
#else
#define MTFN_UNROLL
#endif

namespace mtfn {
namespace {

#if MTFN_LANES_SSE2
struct F4 {
  static constexpr int lanes = 4;
  __m128 x;
  static F4 load(const float* p) { return {_mm_loadu_ps(p)}; }
  static F4 all(float a) { return {_mm_set1_ps(a)}; }
  void store(float* p) const { _mm_storeu_ps(p, x); }
  /// Horizontal sum, in double, lanes in order.
  double sum() const {
    alignas(16) float l[4];
    _mm_store_ps(l, x);
    return (double(l[0]) + l[1]) + (double(l[2]) + l[3]);
  }
};
inline F4 operator+(F4 a, F4 b) { return {_mm_add_ps(a.x, b.x)}; }
inline F4 operator-(F4 a, F4 b) { return {_mm_sub_ps(a.x, b.x)}; }
inline F4 operator*(F4 a, F4 b) { return {_mm_mul_ps(a.x, b.x)}; }
inline F4 operator/(F4 a, F4 b) { return {_mm_div_ps(a.x, b.x)}; }
inline F4 sqrt(F4 a) { return {_mm_sqrt_ps(a.x)}; }
/// Lane-wise max; b where either is NaN.
inline F4 max(F4 a, F4 b) { return {_mm_max_ps(a.x, b.x)}; }
/// c where a < b, else 0.
inline F4 whereLess(F4 a, F4 b, F4 c) { return {_mm_and_ps(_mm_cmplt_ps(a.x, b.x), c.x)}; }
#else
struct F4 {
  static constexpr int lanes = 4;
  float x[4];
  static F4 load(const float* p) { return {{p[0], p[1], p[2], p[3]}}; }
  static F4 all(float a) { return {{a, a, a, a}}; }
  void store(float* p) const { std::copy(x, x + 4, p); }
  double sum() const { return (double(x[0]) + x[1]) + (double(x[2]) + x[3]); }
};
#define MTFN_F4_OP(op)                                                                 \
  inline F4 operator op(F4 a, F4 b) {                                                  \
    return {{a.x[0] op b.x[0], a.x[1] op b.x[1], a.x[2] op b.x[2], a.x[3] op b.x[3]}}; \
  }
MTFN_F4_OP(+)
MTFN_F4_OP(-)
MTFN_F4_OP(*)
MTFN_F4_OP(/)
#undef MTFN_F4_OP
inline F4 sqrt(F4 a) { return {{std::sqrt(a.x[0]), std::sqrt(a.x[1]), std::sqrt(a.x[2]), std::sqrt(a.x[3])}}; }
inline F4 max(F4 a, F4 b) {
  F4 r;
  for (int l = 0; l < 4; ++l) r.x[l] = a.x[l] > b.x[l] ? a.x[l] : b.x[l];
  return r;
}
inline F4 whereLess(F4 a, F4 b, F4 c) {
  F4 r;
  for (int l = 0; l < 4; ++l) r.x[l] = a.x[l] < b.x[l] ? c.x[l] : 0.0f;
  return r;
}
#endif

#if defined(__AVX2__)
struct F8 {
  static constexpr int lanes = 8;
  __m256 x;
  static F8 load(const float* p) { return {_mm256_loadu_ps(p)}; }
  static F8 all(float a) { return {_mm256_set1_ps(a)}; }
  void store(float* p) const { _mm256_storeu_ps(p, x); }
  double sum() const {
    alignas(32) float l[8];
    _mm256_store_ps(l, x);
    double s = 0;
    for (float v : l) s += v;
    return s;
  }
};
inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.x, b.x)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.x, b.x)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.x, b.x)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.x, b.x)}; }
inline F8 sqrt(F8 a) { return {_mm256_sqrt_ps(a.x)}; }
inline F8 max(F8 a, F8 b) { return {_mm256_max_ps(a.x, b.x)}; }
inline F8 whereLess(F8 a, F8 b, F8 c) { return {_mm256_and_ps(_mm256_cmp_ps(a.x, b.x, _CMP_LT_OQ), c.x)}; }
#endif

} // namespace
} // namespace mtfn
