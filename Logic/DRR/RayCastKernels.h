#pragma once
// Internal to the ray caster (RayCaster.cxx): the inner loops that march a group of rays
// through the padded attenuation volume. Not part of the engine's API.
//
// All positions are continuous indices of the *padded* grid (unpadded index + 1). The
// caller guarantees that every active sample lies in [0, n_padded - 1) on each axis, so
// the 8 trilinear neighbours of a sample are inside the storage and truncation toward
// zero equals floor: the kernels need no bounds test and no floor().
#include <cstddef>
#include <cstdint>

namespace mtfn::drr_detail {

constexpr int kMaxLanes = 16;

/// Up to kMaxLanes rays. Ray l's sample t (integer) is at base_l + t * inc_l and is
/// active for tStart_l <= t < tEnd_l (an empty range for an unused lane).
struct alignas(64) RayGroup {
  float bx[kMaxLanes], by[kMaxLanes], bz[kMaxLanes];
  float ix[kMaxLanes], iy[kMaxLanes], iz[kMaxLanes];
  std::int32_t tStart[kMaxLanes], tEnd[kMaxLanes];
  std::int32_t tMin = 0, tMax = 0; ///< union of the lanes' ranges
};

struct KernelVolume {
  const float* data = nullptr;
  std::ptrdiff_t strideJ = 0, strideK = 0; ///< elements
};

/// sums[l] = sum over the active samples of ray l of the trilinear value (no step factor).
void marchScalar(const KernelVolume& vol, const RayGroup& g, int lanes, float* sums);
/// 8 lanes; requires AVX2 + FMA and a padded volume of fewer than 2^31 voxels.
void marchAVX2(const KernelVolume& vol, const RayGroup& g, float* sums);
/// 16 lanes; requires AVX-512F and a padded volume of fewer than 2^31 voxels.
void marchAVX512(const KernelVolume& vol, const RayGroup& g, float* sums);

bool cpuHasAVX2();
bool cpuHasAVX512();

} // namespace mtfn::drr_detail
