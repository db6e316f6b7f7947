#include "DRR/SiddonTracer.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "DRR/DrrGeometry.h"

#include <cmath>
#include <limits>

namespace mtfn {

namespace {

// Jacobs' walk in continuous index space. The segment is p + t d, t in [0, 1], and is
// `length` mm long; voxel i along an axis spans [i - 0.5, i + 0.5]. Working in index
// space keeps the plane positions integers, and the parameter t is the same in index
// and physical space because the map between them is affine.
double walk(const AttenuationVolume& vol, const Vec3& p, const Vec3& d, double length, int* visits) {
  if (visits) *visits = 0;
  const auto& n = vol.size();
  double t0 = 0.0, t1 = 1.0;
  if (!clipToBox(p, d, Vec3(-0.5, -0.5, -0.5), Vec3(n[0] - 0.5, n[1] - 0.5, n[2] - 0.5), t0, t1)) return 0.0;

  // Boundary coordinates: plane m of an axis lies at b = m (m = 0..n), b = index + 0.5.
  const double inf = std::numeric_limits<double>::infinity();
  int idx[3], step[3];
  double tNext[3], tDelta[3];
  const std::ptrdiff_t stride[3] = {1, vol.strideJ(), vol.strideK()};
  // The first voxel follows from the entry point, which lies on an entry plane up to
  // rounding: a coordinate within kOnPlane of a plane counts as on it, so the walk never
  // starts in the voxel before the entry (that would shift every later segment by one).
  constexpr double kOnPlane = 1e-9;
  for (int a = 0; a < 3; ++a) {
    const double b0 = p[a] + 0.5 + t0 * d[a];
    if (d[a] > 0.0) {
      step[a] = 1;
      tDelta[a] = 1.0 / d[a];
      idx[a] = static_cast<int>(std::floor(b0 + kOnPlane));
    } else if (d[a] < 0.0) {
      step[a] = -1;
      tDelta[a] = -1.0 / d[a];
      idx[a] = static_cast<int>(std::ceil(b0 - kOnPlane)) - 1;
    } else {
      step[a] = 0;
      tDelta[a] = inf;
      idx[a] = static_cast<int>(std::floor(b0));
    }
    idx[a] = std::min(n[a] - 1, std::max(0, idx[a]));
    // Parameter of the plane through which the ray leaves voxel idx along this axis.
    if (d[a] > 0.0) tNext[a] = t0 + (idx[a] + 1 - b0) * tDelta[a];
    else if (d[a] < 0.0) tNext[a] = t0 + (b0 - idx[a]) * tDelta[a];
    else tNext[a] = inf;
  }

  const float* mu = vol.padded() + vol.paddedOffset(idx[0], idx[1], idx[2]);
  double sum = 0.0, t = t0;
  int count = 0;
  while (t < t1) {
    int a = 0;
    if (tNext[1] < tNext[a]) a = 1;
    if (tNext[2] < tNext[a]) a = 2;
    const double tEnd = std::max(t, std::min(tNext[a], t1));
    sum += static_cast<double>(*mu) * (tEnd - t);
    ++count;
    t = tEnd;
    if (tNext[a] >= t1) break;
    idx[a] += step[a];
    if (idx[a] < 0 || idx[a] >= n[a]) break;
    mu += step[a] * stride[a];
    tNext[a] += tDelta[a];
  }
  if (visits) *visits = count;
  return sum * length;
}

} // namespace

double siddonLineIntegral(const AttenuationVolume& volume, const Vec3& p1, const Vec3& p2, int* voxelVisits) {
  if (volume.empty()) throw InputError("Siddon tracer: the attenuation volume has no voxels");
  if (!p1.allFinite() || !p2.allFinite()) throw InputError("Siddon tracer: a ray end point is not finite");
  const Vec3 a = volume.continuousIndex(p1), b = volume.continuousIndex(p2);
  return walk(volume, a, b - a, (p2 - p1).norm(), voxelVisits);
}

cv::Mat siddonDrr(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource, int threads,
                  const cv::Mat& mask) {
  checkDrrInputs("Siddon tracer", volume, camera, patientToSource, mask);
  const DrrRays rays = makeDrrRays(volume, camera, patientToSource);
  cv::Mat out(camera.height(), camera.width(), CV_32F, cv::Scalar(0));
  parallelFor(
      camera.height(), threads,
      [&](long vb, long ve) {
        for (long v = vb; v < ve; ++v) {
          float* row = out.ptr<float>(static_cast<int>(v));
          const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(static_cast<int>(v));
          for (int u = 0; u < camera.width(); ++u) {
            if (m && !m[u]) continue;
            row[u] = static_cast<float>(walk(volume, rays.source, rays.direction(u, static_cast<double>(v)),
                                             rays.segmentLength(u, static_cast<double>(v)), nullptr));
          }
        }
      },
      1);
  return out;
}

} // namespace mtfn
