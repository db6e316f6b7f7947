#pragma once
// The fast DRR: trilinear ray marching through an attenuation volume (Docs/Algorithms.md §7.4).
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
// Sampling (RaySampling):
// - Uniform (default): trilinear samples at fixed distances m * step (m = 1, 2, ...) from
//   the focal spot, L ~= step * sum_m f(m * step). Because the field vanishes on the
//   clipping box, a sample entering or leaving it changes nothing abruptly: the DRR is
//   continuous in the pose, which the optimisers rely on. For a uniform box this
//   reproduces the exact length up to the sampling error at the box's linear ramps.
// - VoxelPlanes (Joseph 1982): one sample where the ray crosses each voxel plane normal to
//   the image's dominant axis (the volume axis closest to the principal ray); there the
//   trilinear field is bilinear in the plane, so a sample needs 4 voxels instead of 8,
//   and the step is the plane spacing / cos(angle to that axis). About 2x faster, the
//   same accuracy class; the DRR is continuous in the pose except where the dominant axis
//   changes (views at about 45 degrees to two volume axes).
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

/// Where the samples lie along a ray (see the file comment).
enum class RaySampling { Uniform, VoxelPlanes };

struct RayCastOptions {
  RaySampling sampling = RaySampling::Uniform;
  /// Uniform sampling: distance between samples along the ray, mm (> 0). Unset: the
  /// volume's smallest voxel spacing (of the coarse grid for a down-sampled volume).
  /// VoxelPlanes sampling: not used (checked all the same when set).
  std::optional<double> stepMm;
  int threads = 0; ///< 0 = all cores
  /// Optional CV_8UC1 detector mask of the camera's size: only pixels with mask != 0 are
  /// cast, the others are 0.
  cv::Mat mask;
  SimdKernel kernel = SimdKernel::Auto;
};

/// The DRR (CV_32F, rows = v, cols = u). Throws InputError for a non-rigid pose, an empty
/// volume, a detector without pixels, a step <= 0, not finite or below 1/1000 voxel, a
/// focal spot inside the volume, a mask of the wrong type or size, a kernel this CPU
/// cannot run.
cv::Mat castDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                const RayCastOptions& options = {});

/// The same into `out`, reallocated only when its size or type differ (for callers that
/// render many DRRs of one size, such as the optimisers).
void castDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
             const RayCastOptions& options, cv::Mat& out);

/// What castDrr will do for these inputs, for logs and benchmarks (inputs not checked).
struct RayCastPlan {
  /// VoxelPlanes falls back to Uniform when some ray of the image runs too obliquely to
  /// the planes (more than about 63 degrees, in index units, from their normal).
  RaySampling sampling = RaySampling::Uniform;
  SimdKernel kernel = SimdKernel::Scalar; ///< the kernel that runs
  double stepMm = 0;                      ///< sample spacing along the principal ray, mm
  int planeAxis = -1;                     ///< VoxelPlanes: the volume axis (0, 1, 2) whose planes are sampled
};
RayCastPlan planRayCast(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                        const RayCastOptions& options = {});

/// The kernel that `requested` resolves to on this CPU (Auto -> the widest supported).
SimdKernel resolveSimdKernel(SimdKernel requested);
bool simdKernelSupported(SimdKernel kernel);
const char* simdKernelName(SimdKernel kernel);     ///< "auto", "scalar", "avx2", "avx512"
const char* raySamplingName(RaySampling sampling); ///< "uniform", "voxel-planes"

} // namespace mtfn
