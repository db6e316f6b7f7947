#pragma once
// The engine's 3D image: voxels in x-fastest order with ITK/LPS physical geometry.
// Voxel centre of index (i, j, k) is at origin + direction * diag(spacing) * (i, j, k) (mm).
#include "Geometry/RigidTransform.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mtfn {

template <class T>
struct Volume {
  std::array<int, 3> size{0, 0, 0};  ///< voxels along i, j, k
  Vec3 spacing{1, 1, 1};             ///< mm
  Vec3 origin{0, 0, 0};              ///< mm, LPS, centre of voxel (0,0,0)
  Mat3 direction = Mat3::Identity(); ///< columns: LPS directions of the i, j, k axes
  std::vector<T> voxels;

  Volume() = default;
  Volume(std::array<int, 3> n, const Vec3& sp, const Vec3& org, const Mat3& dir = Mat3::Identity(), T fill = T())
      : size(n), spacing(sp), origin(org), direction(dir), voxels(static_cast<size_t>(n[0]) * n[1] * n[2], fill) {}

  size_t voxelCount() const { return static_cast<size_t>(size[0]) * size[1] * size[2]; }
  size_t offset(int i, int j, int k) const { return (static_cast<size_t>(k) * size[1] + j) * size[0] + i; }
  T& at(int i, int j, int k) { return voxels[offset(i, j, k)]; }
  const T& at(int i, int j, int k) const { return voxels[offset(i, j, k)]; }

  /// 4x4 affine from continuous voxel index to LPS physical point (mm).
  Mat4 indexToPhysical() const {
    Mat4 A = Mat4::Identity();
    A.topLeftCorner<3, 3>() = direction * spacing.asDiagonal();
    A.topRightCorner<3, 1>() = origin;
    return A;
  }
  Vec3 physicalPoint(const Vec3& index) const { return origin + direction * spacing.cwiseProduct(index); }
  Vec3 continuousIndex(const Vec3& p) const { return (direction.transpose() * (p - origin)).cwiseQuotient(spacing); }
  /// Physical centre of the voxel grid (mm, LPS).
  Vec3 center() const { return physicalPoint(Vec3((size[0] - 1) / 2.0, (size[1] - 1) / 2.0, (size[2] - 1) / 2.0)); }
};

using VolumeF = Volume<float>;

/// Why the geometry of a volume is unusable (no voxels, zero/negative/non-finite spacing,
/// non-orthonormal direction, voxel count not matching the size), or "" when it is fine.
template <class T>
std::string volumeProblem(const Volume<T>& v);

} // namespace mtfn
