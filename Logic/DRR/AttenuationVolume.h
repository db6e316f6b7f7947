#pragma once
// The linear-attenuation (mu) volume the DRR engine traces: prepared once from a CT, at
// full resolution or block-averaged by an integer factor per axis for coarse pyramid levels.
//
// Storage is zero-padded by one voxel on every side. That padding is what lets the ray
// caster read the 8 trilinear neighbours without a bounds test, and it defines the
// continuous field the ray caster integrates: the trilinear interpolant of the voxel
// values with mu = 0 outside the grid. That field is continuous, vanishes on the padded
// box and has, along any grid axis, the same integral as the piecewise-constant field the
// exact (Siddon) tracer uses (a uniform box of n voxels integrates to n * spacing * mu).
#include "Volume/Volume.h"

#include <array>
#include <cstddef>
#include <vector>

namespace mtfn {

/// mu_water of the project's default HU -> mu map (Docs/Conventions.md "Intensities"): water at about 70 keV, 1/mm.
constexpr double kMuWater70keV = 0.0194;

/// HU -> linear attenuation (1/mm): mu = mu_water * max(0, 1 + HU / 1000).
inline float huToMu(float hu, double muWater = kMuWater70keV) {
  const double mu = muWater * (1.0 + static_cast<double>(hu) / 1000.0);
  return mu > 0.0 ? static_cast<float>(mu) : 0.0f;
}

/// Index box [lo, hi] (inclusive, voxel indices of the unpadded grid).
struct IndexBox {
  std::array<int, 3> lo{0, 0, 0};
  std::array<int, 3> hi{-1, -1, -1};
  bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
};

struct AttenuationOptions {
  double muWater = kMuWater70keV; ///< 1/mm; must be > 0 and finite
  /// Block-average factor per axis (i, j, k), each >= 1. The coarse grid has
  /// ceil(n / f) voxels per axis; a partial block at the high end is averaged over the
  /// full f^3 block with the missing voxels counted as air (mu = 0), which keeps the
  /// attenuation "mass" (sum of mu * voxel volume) of the CT.
  std::array<int, 3> downsample{1, 1, 1};
  int threads = 0; ///< 0 = all cores
};

class AttenuationVolume {
public:
  AttenuationVolume() = default;

  /// mu from a CT in HU (Docs/Conventions.md "Intensities"), then optional block averaging (averaging in the
  /// mu domain, after the clamp at 0). Throws InputError for an unusable volume (no voxels,
  /// bad spacing or direction) or bad options.
  static AttenuationVolume fromCT(const VolumeF& ctHU, const AttenuationOptions& options = {});
  /// The same from a volume that already holds mu (1/mm; negative values are an
  /// InputError). options.muWater is not used.
  static AttenuationVolume fromMu(const VolumeF& mu, const AttenuationOptions& options = {});

  bool empty() const { return size_[0] == 0; }

  // Geometry of the (possibly coarse) mu grid, same conventions as Volume (LPS, mm):
  // voxel centre of index (i, j, k) at origin + direction * diag(spacing) * (i, j, k).
  const std::array<int, 3>& size() const { return size_; }
  const Vec3& spacing() const { return spacing_; }
  const Vec3& origin() const { return origin_; }
  const Mat3& direction() const { return direction_; }
  double minSpacing() const { return spacing_.minCoeff(); }
  const std::array<int, 3>& downsampleFactor() const { return factor_; }

  /// Continuous index (unpadded grid) of a physical point and back.
  Vec3 continuousIndex(const Vec3& pLPS) const {
    return (direction_.transpose() * (pLPS - origin_)).cwiseQuotient(spacing_);
  }
  Vec3 physicalPoint(const Vec3& index) const { return origin_ + direction_ * spacing_.cwiseProduct(index); }

  /// mu (1/mm) of voxel (i, j, k) of the unpadded grid; 0 outside it.
  float mu(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= size_[0] || j >= size_[1] || k >= size_[2]) return 0.0f;
    return data_[paddedOffset(i, j, k)];
  }

  /// Smallest index box holding every voxel with mu > 0 (empty if the volume is all air).
  /// The field is exactly zero outside this box grown by one voxel, so rays are clipped to it.
  const IndexBox& nonZeroBox() const { return nonZero_; }

  // Padded storage for the ray-casting kernels: (n_i + 2) x (n_j + 2) x (n_k + 2) floats,
  // x fastest; unpadded voxel (i, j, k) lives at padded index (i + 1, j + 1, k + 1).
  const float* padded() const { return data_.data(); }
  const std::array<int, 3>& paddedSize() const { return psize_; }
  std::ptrdiff_t strideJ() const { return psize_[0]; }
  std::ptrdiff_t strideK() const { return static_cast<std::ptrdiff_t>(psize_[0]) * psize_[1]; }
  std::size_t paddedOffset(int i, int j, int k) const {
    return (static_cast<std::size_t>(k + 1) * psize_[1] + (j + 1)) * psize_[0] + (i + 1);
  }

  /// The mu grid (unpadded) as a plain volume, e.g. to write it out or inspect it.
  VolumeF toVolume() const;

  /// Bytes held by the padded storage.
  std::size_t memoryBytes() const { return data_.size() * sizeof(float); }

private:
  template <class Map>
  static AttenuationVolume build(const VolumeF& in, const AttenuationOptions& options, Map map);

  std::array<int, 3> size_{0, 0, 0};
  std::array<int, 3> psize_{0, 0, 0};
  std::array<int, 3> factor_{1, 1, 1};
  Vec3 spacing_{1, 1, 1};
  Vec3 origin_{0, 0, 0};
  Mat3 direction_ = Mat3::Identity();
  std::vector<float> data_;
  IndexBox nonZero_;
};

} // namespace mtfn
