#pragma once
// Run-time CPU feature tests for the kernels that dispatch to wider SIMD (the DRR ray
// caster, the fiducial detector's sphere fits): the default build targets baseline x86-64.
namespace mtfn {

#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
inline bool cpuSupportsAVX2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}
inline bool cpuSupportsFMA() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("fma") != 0;
}
inline bool cpuSupportsAVX512F() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") != 0;
}
#else
inline bool cpuSupportsAVX2() { return false; }
inline bool cpuSupportsFMA() { return false; }
inline bool cpuSupportsAVX512F() { return false; }
#endif

} // namespace mtfn
