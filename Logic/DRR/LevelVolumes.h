#pragma once
// Attenuation volumes for the pyramid levels of one C-arm camera (Docs/Conventions.md "Levels"),
// prepared once per CT: a level-k DRR has pixels k times larger, so tracing the
// full-resolution CT for it wastes work and memory bandwidth on detail the pixel averages
// away. Each level gets the CT block-averaged by the integer factor per axis that brings
// the voxel side nearest to `ratio` pixel footprints at the isocentre (never below 1);
// levels whose factors coincide share one volume. With ratio 1 a level's DRR is about as
// close to the block average of the full-resolution DRR (what a level's fixed image is) as
// a DRR traced through the full-resolution CT: the coarse voxels blur about as much as the
// pixel does, where the fine ones alias (Docs/Benchmarks-DRR.md has the figures).
#include "DRR/AttenuationVolume.h"
#include "DRR/RayCaster.h"
#include "Geometry/CArmCamera.h"

#include <map>
#include <memory>
#include <vector>

namespace mtfn {

/// Size of a detector pixel projected to the isocentre plane (mm): pixel spacing divided by
/// the magnification SID / SOD, the finer of u and v. sod in mm, 0 < sod <= SID.
double pixelFootprintMm(const CArmCamera& camera, double sodMm);

/// Per axis f = max(1, round(ratio * footprint / spacing)).
std::array<int, 3> downsampleForFootprint(const Vec3& spacing, double footprintMm, double ratio = 1.0);

class LevelVolumes {
public:
  struct Options {
    AttenuationOptions attenuation;   ///< HU -> mu and threads; its downsample is ignored
    double ratio = 1.0;               ///< aimed-at coarse voxel side / pixel footprint
    std::map<int, double> levelRatio; ///< per level, overriding `ratio` (e.g. a cheaper fine level)
  };

  /// Prepares the volumes of `levels` (each >= 1) for `fullResolution` (the level-1
  /// camera) with the source-isocentre distance sodMm. Throws InputError for bad input.
  LevelVolumes(const VolumeF& ctHU, const CArmCamera& fullResolution, double sodMm, const std::vector<int>& levels,
               const Options& options);
  LevelVolumes(const VolumeF& ctHU, const CArmCamera& fullResolution, double sodMm, const std::vector<int>& levels)
      : LevelVolumes(ctHU, fullResolution, sodMm, levels, Options()) {}

  const std::vector<int>& levels() const { return levels_; }
  /// The volume for a prepared level (InputError for another level).
  const AttenuationVolume& volume(int level) const;
  CArmCamera camera(int level) const { return full_.atLevel(level); }
  double footprintMm(int level) const { return pixelFootprintMm(camera(level), sod_); }
  /// Options for castDrr at this level: voxel-plane sampling, which ties the step to the
  /// level's voxels and so to its pixel footprint.
  RayCastOptions castOptions(int level, int threads = 0) const;
  /// Bytes held by the distinct volumes.
  std::size_t memoryBytes() const;

private:
  CArmCamera full_;
  double sod_ = 0;
  std::vector<int> levels_;
  std::map<int, std::shared_ptr<const AttenuationVolume>> byLevel_;
};

} // namespace mtfn
