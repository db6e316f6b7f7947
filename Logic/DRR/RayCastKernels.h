#pragma once
// Internal to the ray caster (RayCaster.cxx): the inner loops that march a group of rays
// through the padded attenuation volume. Not part of the engine's API.
//
// All positions are continuous indices of the *padded* grid (unpadded index + 1). The
// caller guarantees that every active sample lies in [0, n_padded - 1) on each axis, so
// the neighbours of a sample are inside the storage and truncation toward zero equals
// floor: the kernels need no bounds test and no floor().
//
// Why pairs: the volume is x-fastest, so the two x-neighbours of a sample are adjacent
// floats and one 64-bit gather fetches both. Gather instructions, not their elements, are
// what costs on the CPUs measured (Docs/Benchmarks-DRR.md), so this halves the cost.
#include <cstddef>
#include <cstdint>

namespace mtfn::drr_detail {

constexpr int kMaxLanes = 16;

/// Trilinear marching at a fixed step: ray l's sample t (integer) is at
/// base_l + t * inc_l and is active for tStart_l <= t < tEnd_l (empty for unused lanes).
struct alignas(64) RayGroup {
  float bx[kMaxLanes], by[kMaxLanes], bz[kMaxLanes];
  float ix[kMaxLanes], iy[kMaxLanes], iz[kMaxLanes];
  std::int32_t tStart[kMaxLanes], tEnd[kMaxLanes];
  std::int32_t tMax = 0; ///< the lanes' ranges lie in [0, tMax)
};

/// Plane sampling: every lane samples the same plane of the dominant axis at counter t,
/// the plane whose padded storage starts at element planeOffset0 + t * planeStep. Within
/// it, ray l is at (b, c) = base_l + t * inc_l (padded indices of the two in-plane axes),
/// active for tStart_l <= t < tEnd_l.
struct alignas(64) PlaneGroup {
  float bb[kMaxLanes], bc[kMaxLanes];
  float ib[kMaxLanes], ic[kMaxLanes];
  std::int32_t tStart[kMaxLanes], tEnd[kMaxLanes];
  std::int32_t tMax = 0;
  std::ptrdiff_t planeOffset0 = 0, planeStep = 0;
};

struct KernelVolume {
  const float* data = nullptr;
  std::ptrdiff_t strideJ = 0, strideK = 0; ///< elements
};

/// In-plane strides of a plane kernel: b and c axes (elements). bIsX: strideB == 1, so
/// the b-neighbours are adjacent and fetched in pairs.
struct PlaneStrides {
  std::ptrdiff_t strideB = 1, strideC = 0;
  bool bIsX = true;
};

// Results: sums[l] = sum over ray l's active samples of the interpolated mu (no step
// factor). Trilinear kernels: 8 neighbours; plane kernels: 4 (bilinear in the plane).
void marchScalar(const KernelVolume& vol, const RayGroup& g, int lanes, float* sums);
void marchPlanesScalar(const KernelVolume& vol, const PlaneStrides& s, const PlaneGroup& g, int lanes, float* sums);

// 8 lanes; AVX2 + FMA. 16 lanes; AVX-512F. Both need a padded volume of < 2^31 voxels.
void marchAVX2(const KernelVolume& vol, const RayGroup& g, float* sums);
void marchPlanesAVX2(const KernelVolume& vol, const PlaneStrides& s, const PlaneGroup& g, float* sums);
void marchAVX512(const KernelVolume& vol, const RayGroup& g, float* sums);
void marchPlanesAVX512(const KernelVolume& vol, const PlaneStrides& s, const PlaneGroup& g, float* sums);

bool cpuHasAVX2();
bool cpuHasAVX512();

} // namespace mtfn::drr_detail
