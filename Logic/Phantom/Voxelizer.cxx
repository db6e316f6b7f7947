#include "Phantom/Voxelizer.h"

#include "Core/Parallel.h"

#include <cmath>

namespace mtfn::phantom {

Voxelizer::Voxelizer(VolumeF& volume, int supersampling, int threads)
    : vol_(volume),
      ss_(std::max(1, supersampling)),
      threads_(threads),
      indexToPhysical_(volume.indexToPhysical()),
      halfDiagonal_(0.5 * volume.spacing.norm()) {
  const Mat3 A = indexToPhysical_.topLeftCorner<3, 3>();
  for (int k = 0; k < ss_; ++k)
    for (int j = 0; j < ss_; ++j)
      for (int i = 0; i < ss_; ++i) {
        const Vec3 d((i + 0.5) / ss_ - 0.5, (j + 0.5) / ss_ - 0.5, (k + 0.5) / ss_ - 0.5);
        subOffsets_.push_back(A * d);
      }
}

void Voxelizer::paint(const Shape& shape, float hu) {
  // Index range covering the shape's box: map the 8 box corners to continuous indices.
  const Box3 b = shape.box();
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? b.hi.x() : b.lo.x(), (c & 2) ? b.hi.y() : b.lo.y(), (c & 4) ? b.hi.z() : b.lo.z());
    const Vec3 idx = vol_.continuousIndex(corner);
    lo = lo.cwiseMin(idx);
    hi = hi.cwiseMax(idx);
  }
  int i0[3], i1[3];
  for (int a = 0; a < 3; ++a) {
    i0[a] = std::max(0, static_cast<int>(std::floor(lo[a])) - 1);
    i1[a] = std::min(vol_.size[a] - 1, static_cast<int>(std::ceil(hi[a])) + 1);
    if (i0[a] > i1[a]) return; // outside the grid
  }
  const Mat3 A = indexToPhysical_.topLeftCorner<3, 3>();
  const Vec3 o = indexToPhysical_.topRightCorner<3, 1>();
  const double inv = 1.0 / subOffsets_.size();
  parallelFor(
      i1[2] - i0[2] + 1, threads_,
      [&](long kb, long ke) {
        for (long kk = kb; kk < ke; ++kk) {
          const int k = i0[2] + static_cast<int>(kk);
          for (int j = i0[1]; j <= i1[1]; ++j) {
            float* row = &vol_.voxels[vol_.offset(0, j, k)];
            for (int i = i0[0]; i <= i1[0]; ++i) {
              const Vec3 p = A * Vec3(i, j, k) + o;
              const double d = shape.bound(p);
              if (d > halfDiagonal_) continue;
              if (d < -halfDiagonal_) {
                row[i] = hu;
                continue;
              }
              int inside = 0;
              for (const Vec3& off : subOffsets_) inside += shape.bound(p + off) < 0.0;
              if (inside == 0) continue;
              const double f = inside * inv;
              row[i] = static_cast<float>((1.0 - f) * row[i] + f * hu);
            }
          }
        }
      },
      1);
}

} // namespace mtfn::phantom
