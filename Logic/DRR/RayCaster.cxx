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
using drr_detail::kMaxLanes;
using drr_detail::PlaneGroup;
using drr_detail::PlaneStrides;
using drr_detail::RayGroup;

namespace {

// Samples keep this far (in voxels) inside the clipping box so that float rounding of a
// position (a few 1e-4 voxel for grids of a few thousand voxels) can never push a sample
// past the padded border; the field there is below 1/64 of the edge voxel's value, so the
// sliver left out changes a line integral by at most ~1e-4 voxel * mu.
constexpr double kInset = 1.0 / 64.0;

// VoxelPlanes needs every ray to cross the sampled planes at a useful angle: in index
// units |d_axis| >= kMinPlaneSlope * |d_other| for both other axes (about 63 degrees).
constexpr double kMinPlaneSlope = 0.5;

bool fitsInt32Offsets(const AttenuationVolume& v) {
  const auto& p = v.paddedSize();
  return static_cast<double>(p[0]) * p[1] * p[2] < 2147483647.0;
}

int lanesOf(SimdKernel k) { return k == SimdKernel::AVX512 ? 16 : 8; }

/// Everything castDrr derives from its inputs before marching.
struct Setup {
  RayCastPlan plan;
  DrrRays rays;
  Vec3 src;    ///< focal spot, padded continuous index
  Vec3 lo, hi; ///< clipping box, padded continuous index
};

// The volume axis for plane sampling and whether all rays allow it: the axis with the
// largest |component| of the principal ray (in index units), checked at the image corners
// (the rays' directions are convex combinations of the corners', and the admissible set
// of directions is a convex cone, so the corners decide).
int choosePlaneAxis(const DrrRays& rays, const CArmCamera& cam) {
  const Vec2 c = cam.principalPoint();
  const Vec3 d0 = rays.direction(c.x(), c.y());
  int a = 0;
  d0.cwiseAbs().maxCoeff(&a);
  const double W = cam.width() - 1, H = cam.height() - 1;
  for (const Vec2& uv : {Vec2(0, 0), Vec2(W, 0), Vec2(0, H), Vec2(W, H), c}) {
    const Vec3 d = rays.direction(uv.x(), uv.y());
    if (d[a] * d0[a] <= 0.0) return -1;
    for (int b = 0; b < 3; ++b)
      if (b != a && std::abs(d[a]) < kMinPlaneSlope * std::abs(d[b])) return -1;
  }
  return a;
}

Setup makeSetup(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                const RayCastOptions& options) {
  Setup s;
  s.rays = makeDrrRays(volume, camera, patientToSource);
  s.src = s.rays.source + Vec3::Ones();
  // Padded coordinates (unpadded + 1). The field is non-zero only strictly between the
  // centres of the zero voxels bordering the non-zero box: (lo - 1, hi + 1) unpadded.
  const IndexBox& nz = volume.nonZeroBox();
  for (int a = 0; a < 3; ++a) {
    s.lo[a] = nz.lo[a] + kInset;
    s.hi[a] = nz.hi[a] + 2 - kInset;
  }
  SimdKernel kernel = resolveSimdKernel(options.kernel);
  if (kernel != SimdKernel::Scalar && !fitsInt32Offsets(volume)) kernel = SimdKernel::Scalar;
  s.plan.kernel = kernel;
  s.plan.sampling = RaySampling::Uniform;
  s.plan.stepMm = options.stepMm ? *options.stepMm : volume.minSpacing();
  if (options.sampling == RaySampling::VoxelPlanes) {
    const int a = choosePlaneAxis(s.rays, camera);
    if (a >= 0) {
      const Vec2 c = camera.principalPoint();
      const Vec3 d = s.rays.direction(c.x(), c.y());
      s.plan.sampling = RaySampling::VoxelPlanes;
      s.plan.planeAxis = a;
      s.plan.stepMm = s.rays.segmentLength(c.x(), c.y()) / std::abs(d[a]);
    }
  }
  return s;
}

// ---------------------------------------------------------------------------- Uniform
void castUniform(const AttenuationVolume& volume, const CArmCamera& camera, const RayCastOptions& options,
                 const Setup& s, cv::Mat& out) {
  const double step = s.plan.stepMm;
  const float stepF = static_cast<float>(step);
  const int W = camera.width(), H = camera.height();
  const int lanes = lanesOf(s.plan.kernel);
  const KernelVolume kv{volume.padded(), volume.strideJ(), volume.strideK()};
  const Vec3 dirU = s.rays.pixelToIndex.col(0), srcU = s.rays.pixelToSource.col(0);

  parallelFor(H, options.threads, [&](long vb, long ve) {
    RayGroup g;
    long long m0[kMaxLanes];
    Vec3 q[kMaxLanes];
    float sums[kMaxLanes];
    for (long v = vb; v < ve; ++v) {
      float* row = out.ptr<float>(static_cast<int>(v));
      const unsigned char* mrow = options.mask.empty() ? nullptr : options.mask.ptr<unsigned char>(static_cast<int>(v));
      // Ray of pixel (0, v); moving one column adds the first column of each matrix.
      Vec3 d = s.rays.pixelToIndex * Vec3(0.0, static_cast<double>(v), 1.0);
      Vec3 sv = s.rays.pixelToSource * Vec3(0.0, static_cast<double>(v), 1.0);
      for (int u0 = 0; u0 < W; u0 += lanes) {
        long long first = std::numeric_limits<long long>::max();
        int used = 0;
        for (int l = 0; l < lanes; ++l, d += dirU, sv += srcU) {
          m0[l] = -1;
          const int u = u0 + l;
          if (u >= W || (mrow && !mrow[u])) continue;
          double t0 = 0.0, t1 = 1.0;
          if (!clipToBox(s.src, d, s.lo, s.hi, t0, t1)) continue;
          const double len = sv.norm(); // mm from the focal spot to the pixel
          // Samples m * step (mm from the focal spot) inside [t0, t1] * len.
          const long long a = static_cast<long long>(std::ceil(t0 * len / step));
          const long long b = static_cast<long long>(std::floor(t1 * len / step));
          if (b < a) continue;
          m0[l] = a;
          g.tEnd[l] = static_cast<std::int32_t>(b - a + 1); // the count, for now
          q[l] = d / len;
          first = std::min(first, a);
          used = l + 1;
        }
        if (used == 0) continue;
        // One counter t for the group: ray l's sample m = first + t.
        int tMax = 0;
        for (int l = 0; l < lanes; ++l) {
          if (m0[l] < 0) {
            g.bx[l] = g.by[l] = g.bz[l] = g.ix[l] = g.iy[l] = g.iz[l] = 0.0f;
            g.tStart[l] = g.tEnd[l] = 0;
            continue;
          }
          const Vec3 base = s.src + (static_cast<double>(first) * step) * q[l];
          const Vec3 inc = step * q[l];
          g.bx[l] = static_cast<float>(base.x());
          g.by[l] = static_cast<float>(base.y());
          g.bz[l] = static_cast<float>(base.z());
          g.ix[l] = static_cast<float>(inc.x());
          g.iy[l] = static_cast<float>(inc.y());
          g.iz[l] = static_cast<float>(inc.z());
          const std::int32_t count = g.tEnd[l];
          g.tStart[l] = static_cast<std::int32_t>(m0[l] - first);
          g.tEnd[l] = g.tStart[l] + count;
          tMax = std::max(tMax, static_cast<int>(g.tEnd[l]));
        }
        g.tMax = tMax;
        switch (s.plan.kernel) {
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

// ------------------------------------------------------------------------ VoxelPlanes
void castPlanes(const AttenuationVolume& volume, const CArmCamera& camera, const RayCastOptions& options,
                const Setup& s, cv::Mat& out) {
  const int W = camera.width(), H = camera.height();
  const int lanes = lanesOf(s.plan.kernel);
  const KernelVolume kv{volume.padded(), volume.strideJ(), volume.strideK()};
  const std::ptrdiff_t stride[3] = {1, volume.strideJ(), volume.strideK()};
  const int a = s.plan.planeAxis;
  // In-plane axes: b is x whenever x is in the plane, so its neighbours come in pairs.
  const int b = a == 0 ? 1 : 0, c = a == 2 ? 1 : 2;
  const PlaneStrides ps{stride[b], stride[c], b == 0};
  const Vec2 pp = camera.principalPoint();
  const int sgn = s.rays.direction(pp.x(), pp.y())[a] > 0 ? 1 : -1;
  const Vec3 dirU = s.rays.pixelToIndex.col(0), srcU = s.rays.pixelToSource.col(0);

  parallelFor(H, options.threads, [&](long vb, long ve) {
    PlaneGroup g;
    long long jFirst[kMaxLanes];
    Vec3 dl[kMaxLanes];
    float weight[kMaxLanes];
    float sums[kMaxLanes];
    for (long v = vb; v < ve; ++v) {
      float* row = out.ptr<float>(static_cast<int>(v));
      const unsigned char* mrow = options.mask.empty() ? nullptr : options.mask.ptr<unsigned char>(static_cast<int>(v));
      Vec3 d = s.rays.pixelToIndex * Vec3(0.0, static_cast<double>(v), 1.0);
      Vec3 sv = s.rays.pixelToSource * Vec3(0.0, static_cast<double>(v), 1.0);
      for (int u0 = 0; u0 < W; u0 += lanes) {
        long long j0 = sgn > 0 ? std::numeric_limits<long long>::max() : std::numeric_limits<long long>::min();
        int used = 0;
        for (int l = 0; l < lanes; ++l, d += dirU, sv += srcU) {
          jFirst[l] = std::numeric_limits<long long>::min();
          const int u = u0 + l;
          if (u >= W || (mrow && !mrow[u])) continue;
          double t0 = 0.0, t1 = 1.0;
          if (!clipToBox(s.src, d, s.lo, s.hi, t0, t1)) continue;
          // Planes (integer padded coordinate along a) met between t0 and t1, in the
          // order the ray meets them.
          const double A0 = s.src[a] + t0 * d[a], A1 = s.src[a] + t1 * d[a];
          const long long first =
              sgn > 0 ? static_cast<long long>(std::ceil(A0)) : static_cast<long long>(std::floor(A0));
          const long long last =
              sgn > 0 ? static_cast<long long>(std::floor(A1)) : static_cast<long long>(std::ceil(A1));
          const long long count = sgn * (last - first) + 1;
          if (count <= 0) continue;
          jFirst[l] = first;
          g.tEnd[l] = static_cast<std::int32_t>(count);
          dl[l] = d;
          weight[l] = static_cast<float>(sv.norm() / std::abs(d[a])); // mm between planes
          j0 = sgn > 0 ? std::min(j0, first) : std::max(j0, first);
          used = l + 1;
        }
        if (used == 0) continue;
        int tMax = 0;
        for (int l = 0; l < lanes; ++l) {
          if (jFirst[l] == std::numeric_limits<long long>::min()) {
            g.bb[l] = g.bc[l] = g.ib[l] = g.ic[l] = 0.0f;
            g.tStart[l] = g.tEnd[l] = 0;
            weight[l] = 0.0f;
            continue;
          }
          // Position on plane j0 and its change per plane (sgn planes along a).
          const double tj = (static_cast<double>(j0) - s.src[a]) / dl[l][a];
          g.bb[l] = static_cast<float>(s.src[b] + tj * dl[l][b]);
          g.bc[l] = static_cast<float>(s.src[c] + tj * dl[l][c]);
          g.ib[l] = static_cast<float>(sgn * dl[l][b] / dl[l][a]);
          g.ic[l] = static_cast<float>(sgn * dl[l][c] / dl[l][a]);
          const std::int32_t count = g.tEnd[l];
          g.tStart[l] = static_cast<std::int32_t>(sgn * (jFirst[l] - j0));
          g.tEnd[l] = g.tStart[l] + count;
          tMax = std::max(tMax, static_cast<int>(g.tEnd[l]));
        }
        g.tMax = tMax;
        g.planeOffset0 = static_cast<std::ptrdiff_t>(j0) * stride[a];
        g.planeStep = sgn * stride[a];
        switch (s.plan.kernel) {
          case SimdKernel::AVX512: drr_detail::marchPlanesAVX512(kv, ps, g, sums); break;
          case SimdKernel::AVX2: drr_detail::marchPlanesAVX2(kv, ps, g, sums); break;
          default: drr_detail::marchPlanesScalar(kv, ps, g, used, sums); break;
        }
        const int n = std::min(used, W - u0);
        for (int l = 0; l < n; ++l) row[u0 + l] = sums[l] * weight[l];
      }
    }
  });
}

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

const char* raySamplingName(RaySampling sampling) {
  return sampling == RaySampling::VoxelPlanes ? "voxel-planes" : "uniform";
}

RayCastPlan planRayCast(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource,
                        const RayCastOptions& options) {
  return makeSetup(volume, camera, patientToSource, options).plan;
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
  if (options.stepMm && (!std::isfinite(*options.stepMm) || *options.stepMm <= 0.0)) {
    std::ostringstream s;
    s << "ray caster: the sampling step " << *options.stepMm << " mm is not a positive number";
    throw InputError(s.str());
  }
  // A step this fine is a mistake (units?), and would overflow the 32-bit sample counters.
  if (options.stepMm && *options.stepMm < 1e-3 * volume.minSpacing()) {
    std::ostringstream s;
    s << "ray caster: the sampling step " << *options.stepMm << " mm is below 1/1000 of the smallest voxel spacing ("
      << volume.minSpacing() << " mm)";
    throw InputError(s.str());
  }
  if (!simdKernelSupported(options.kernel))
    throw InputError(std::string("ray caster: this CPU cannot run the ") + simdKernelName(options.kernel) + " kernel");
  if (options.kernel != SimdKernel::Auto && options.kernel != SimdKernel::Scalar && !fitsInt32Offsets(volume))
    throw InputError(std::string("ray caster: the volume is too large for the ") + simdKernelName(options.kernel) +
                     " kernel (2^31 voxels or more); use the scalar kernel");

  out.create(camera.height(), camera.width(), CV_32F);
  out.setTo(cv::Scalar(0));
  if (volume.nonZeroBox().empty()) return; // all air: every line integral is exactly 0

  const Setup s = makeSetup(volume, camera, patientToSource, options);
  if (s.plan.sampling == RaySampling::VoxelPlanes) castPlanes(volume, camera, options, s, out);
  else castUniform(volume, camera, options, s, out);
}

} // namespace mtfn
