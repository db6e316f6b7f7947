#include "DRR/RayCaster.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "DRR/DrrGeometry.h"
#include "DRR/RayCastKernels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace mtfn {

using drr_detail::KernelVolume;
using drr_detail::RayGroup;

namespace {

// Samples keep this far (in voxels) inside the clipping box so that float rounding of a
// position (a few 1e-4 voxel for grids of a few thousand voxels) can never push a sample
// past the padded border; the field there is below 1/64 of the edge voxel's value, so the
// sliver left out changes a line integral by at most ~1e-4 voxel * mu.
constexpr double kInset = 1.0 / 64.0;

bool fitsInt32Offsets(const AttenuationVolume& v) {
  const auto& p = v.paddedSize();
  return static_cast<double>(p[0]) * p[1] * p[2] < 2147483647.0;
}

int lanesOf(SimdKernel k) { return k == SimdKernel::AVX512 ? 16 : 8; }

} // namespace

bool simdKernelSupported(SimdKernel kernel) {
  switch (kernel) {
  case SimdKernel::Auto:
  case SimdKernel::Scalar: return true;
  case SimdKernel::AVX2: return drr_detail::cpuHasAVX2();
  case SimdKernel::AVX512: return drr_detail::cpuHasAVX512();
  }
  return false;
}

SimdKernel resolveSimdKernel(SimdKernel requested) {
  if (requested != SimdKernel::Auto) return requested;
  if (drr_detail::cpuHasAVX512()) return SimdKernel::AVX512;
  if (drr_detail::cpuHasAVX2()) return SimdKernel::AVX2;
  return SimdKernel::Scalar;
}

const char* simdKernelName(SimdKernel kernel) {
  switch (kernel) {
  case SimdKernel::Auto: return "auto";
  case SimdKernel::Scalar: return "scalar";
  case SimdKernel::AVX2: return "avx2";
  case SimdKernel::AVX512: return "avx512";
  }
  return "?";
}

cv::Mat castDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                const RayCastOptions& options) {
  cv::Mat out;
  castDrr(volume, camera, patientToSource, options, out);
  return out;
}

void castDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
             const RayCastOptions& options, cv::Mat& out) {
  checkDrrInputs("ray caster", volume, camera, patientToSource, options.mask);
  const double step = options.stepMm ? *options.stepMm : volume.minSpacing();
  if (!std::isfinite(step) || step <= 0.0) {
    std::ostringstream s;
    s << "ray caster: the sampling step " << step << " mm is not a positive number";
    throw InputError(s.str());
  }
  SimdKernel kernel = resolveSimdKernel(options.kernel);
  if (!simdKernelSupported(kernel))
    throw InputError(std::string("ray caster: this CPU cannot run the ") + simdKernelName(kernel) + " kernel");
  if (kernel != SimdKernel::Scalar && !fitsInt32Offsets(volume)) {
    // The gathers take 32-bit element offsets; only the scalar kernel addresses more.
    if (options.kernel != SimdKernel::Auto)
      throw InputError(std::string("ray caster: the volume is too large for the ") + simdKernelName(kernel) +
                       " kernel (2^31 voxels or more); use the scalar kernel");
    kernel = SimdKernel::Scalar;
  }

  const int W = camera.width(), H = camera.height();
  out.create(H, W, CV_32F);
  out.setTo(cv::Scalar(0));
  const IndexBox& nz = volume.nonZeroBox();
  if (nz.empty()) return; // all air: every line integral is exactly 0

  const DrrRays rays = makeDrrRays(volume, camera, patientToSource);
  // Padded coordinates (unpadded + 1). The field is non-zero only strictly between the
  // centres of the zero voxels bordering the non-zero box: (lo - 1, hi + 1) unpadded.
  const Vec3 src = rays.source + Vec3::Ones();
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = nz.lo[a] + kInset;
    hi[a] = nz.hi[a] + 2 - kInset;
  }
  const Vec3 dirU = rays.pixelToIndex.col(0);
  const Vec3 srcU = rays.pixelToSource.col(0);
  const int lanes = lanesOf(kernel);
  const KernelVolume kv{volume.padded(), volume.strideJ(), volume.strideK()};
  const float stepF = static_cast<float>(step);

  parallelFor(H, options.threads, [&](long vb, long ve) {
    RayGroup g;
    long long m0[drr_detail::kMaxLanes];
    Vec3 q[drr_detail::kMaxLanes];
    float sums[drr_detail::kMaxLanes];
    for (long v = vb; v < ve; ++v) {
      float* row = out.ptr<float>(static_cast<int>(v));
      const unsigned char* mrow = options.mask.empty() ? nullptr : options.mask.ptr<unsigned char>(static_cast<int>(v));
      // Ray of pixel (0, v); moving one column adds the first column of each matrix.
      Vec3 d = rays.pixelToIndex * Vec3(0.0, static_cast<double>(v), 1.0);
      Vec3 s = rays.pixelToSource * Vec3(0.0, static_cast<double>(v), 1.0);
      for (int u0 = 0; u0 < W; u0 += lanes) {
        long long tFirst = std::numeric_limits<long long>::max();
        int used = 0;
        for (int l = 0; l < lanes; ++l, d += dirU, s += srcU) {
          g.tStart[l] = g.tEnd[l] = 0;
          m0[l] = -1;
          const int u = u0 + l;
          if (u >= W || (mrow && !mrow[u])) continue;
          double t0 = 0.0, t1 = 1.0;
          if (!clipToBox(src, d, lo, hi, t0, t1)) continue;
          const double len = s.norm(); // mm from the focal spot to the pixel
          const long long a = static_cast<long long>(std::ceil(t0 * len / step));
          const long long b = static_cast<long long>(std::floor(t1 * len / step));
          if (b < a) continue;
          m0[l] = a;
          g.tEnd[l] = static_cast<std::int32_t>(b - a + 1); // count for now
          q[l] = d / len;
          tFirst = std::min(tFirst, a);
          used = l + 1;
        }
        if (used == 0) continue;
        // One sample counter t for the group: ray l's sample m = tFirst + t.
        int tMax = 0;
        for (int l = 0; l < lanes; ++l) {
          if (m0[l] < 0) {
            g.bx[l] = g.by[l] = g.bz[l] = g.ix[l] = g.iy[l] = g.iz[l] = 0.0f;
            continue;
          }
          const Vec3 base = src + (static_cast<double>(tFirst) * step) * q[l];
          const Vec3 inc = step * q[l];
          g.bx[l] = static_cast<float>(base.x());
          g.by[l] = static_cast<float>(base.y());
          g.bz[l] = static_cast<float>(base.z());
          g.ix[l] = static_cast<float>(inc.x());
          g.iy[l] = static_cast<float>(inc.y());
          g.iz[l] = static_cast<float>(inc.z());
          const std::int32_t count = g.tEnd[l];
          g.tStart[l] = static_cast<std::int32_t>(m0[l] - tFirst);
          g.tEnd[l] = g.tStart[l] + count;
          tMax = std::max(tMax, static_cast<int>(g.tEnd[l]));
        }
        g.tMin = 0;
        g.tMax = tMax;
        switch (kernel) {
        case SimdKernel::AVX512: drr_detail::marchAVX512(kv, g, sums); break;
        case SimdKernel::AVX2: drr_detail::marchAVX2(kv, g, sums); break;
        default: drr_detail::marchScalar(kv, g, used, sums); break;
        }
        const int n = std::min(used, W - u0);
        for (int l = 0; l < n; ++l) row[u0 + l] = sums[l] * stepF;
      }
    }
  });
}

} // namespace mtfn
