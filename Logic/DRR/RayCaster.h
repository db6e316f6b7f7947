#pragma once
// The fast DRR: trilinear ray marching through an attenuation volume (algorithms.md §7.4).
//
// For every pixel of a C-arm camera (any level, CArmCamera::atLevel), the line integral
// of mu (dimensionless, mu * mm) along the segment from the focal spot to the pixel centre,
// for the pose T_Patient^Source (Patient = CT physical LPS mm, Source = camera frame).
//
// What is integrated: the trilinear interpolant of the voxel values with mu = 0 outside the
// grid (AttenuationVolume's zero-padded border). Its support is the box of the voxel centres
// grown by one voxel on every side (continuous index [-1, n] per axis); rays are clipped to
// that box, narrowed to the voxels with mu > 0 (the field is exactly 0 elsewhere), by a slab
// test in continuous-index space.
//
// Sampling: samples lie at fixed distances m * step (m = 1, 2, ...) from the focal spot,
// L ~= step * sum_m f(m * step). Because the field vanishes on the clipping box, a sample
// entering or leaving it changes nothing abruptly: the DRR is continuous in the pose, which
// the optimisers rely on. For a uniform box this reproduces the exact length up to the
// sampling error at the box's linear ramps (well below 1 % at the default step).
//
// Speed: rays are set up in double per pixel, then marched in float in index space with
// precomputed per-sample increments, 8 (AVX2) or 16 (AVX-512) rays at a time with masked
// gathers; the instruction set is chosen at run time (no -march flags needed), with a
// portable scalar kernel as the fallback. Each pixel's value depends only on its own ray,
// so the result is bit-identical for any thread count and identical within float rounding
// between kernels.
#include "DRR/AttenuationVolume.h"
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

#include <optional>

namespace mtfn {

/// Which inner loop marches the rays. Auto = the widest the CPU supports.
enum class SimdKernel { Auto, Scalar, AVX2, AVX512 };

struct RayCastOptions {
  /// Distance between samples along the ray, mm (> 0). Unset: the volume's smallest voxel
  /// spacing (of the coarse grid for a down-sampled volume).
  std::optional<double> stepMm;
  int threads = 0; ///< 0 = all cores
  /// Optional CV_8UC1 detector mask of the camera's size: only pixels with mask != 0 are
  /// cast, the others are 0.
  cv::Mat mask;
  SimdKernel kernel = SimdKernel::Auto;
};

/// The DRR (CV_32F, rows = v, cols = u). Throws InputError for a non-rigid pose, an empty
/// volume, a detector without pixels, a step <= 0 or not finite, a focal spot inside the
/// volume, a mask of the wrong type or size, a kernel this CPU cannot run.
cv::Mat castDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                const RayCastOptions& options = {});

/// The same into `out`, reallocated only when its size or type differ (for callers that
/// render many DRRs of one size, such as the optimisers).
void castDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
             const RayCastOptions& options, cv::Mat& out);

/// The kernel that `requested` resolves to on this CPU (Auto -> the widest supported).
SimdKernel resolveSimdKernel(SimdKernel requested);
bool simdKernelSupported(SimdKernel kernel);
const char* simdKernelName(SimdKernel kernel); ///< "auto", "scalar", "avx2", "avx512"

} // namespace mtfn
