#include "DRR/LevelVolumes.h"

#include "Core/Error.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mtfn {

double pixelFootprintMm(const CArmCamera& camera, double sodMm) {
  if (!std::isfinite(sodMm) || sodMm <= 0.0 || sodMm > camera.sid()) {
    std::ostringstream s;
    s << "pixel footprint: source-isocentre distance " << sodMm << " mm is not in (0, SID = " << camera.sid() << " mm]";
    throw InputError(s.str());
  }
  return camera.pixelSpacing().minCoeff() * sodMm / camera.sid();
}

std::array<int, 3> downsampleForFootprint(const Vec3& spacing, double footprintMm, double ratio) {
  if (!spacing.allFinite() || spacing.minCoeff() <= 0.0 || !std::isfinite(footprintMm) || footprintMm <= 0.0 ||
      !std::isfinite(ratio) || ratio <= 0.0)
    throw InputError("down-sampling factors: spacing, footprint and ratio must be positive numbers");
  std::array<int, 3> f{1, 1, 1};
  for (int a = 0; a < 3; ++a) f[a] = std::max(1, static_cast<int>(std::lround(ratio * footprintMm / spacing[a])));
  return f;
}

LevelVolumes::LevelVolumes(const VolumeF& ctHU, const CArmCamera& fullResolution, double sodMm,
                           const std::vector<int>& levels, const Options& options)
    : full_(fullResolution), sod_(sodMm), levels_(levels) {
  if (levels.empty()) throw InputError("level volumes: no level requested");
  std::map<std::array<int, 3>, std::shared_ptr<const AttenuationVolume>> byFactor;
  for (int k : levels) {
    const CArmCamera cam = full_.atLevel(k); // checks k
    const auto r = options.levelRatio.find(k);
    const double ratio = r == options.levelRatio.end() ? options.ratio : r->second;
    const auto f = downsampleForFootprint(ctHU.spacing, pixelFootprintMm(cam, sodMm), ratio);
    auto& shared = byFactor[f];
    if (!shared) {
      AttenuationOptions a = options.attenuation;
      a.downsample = f;
      shared = std::make_shared<const AttenuationVolume>(AttenuationVolume::fromCT(ctHU, a));
    }
    byLevel_[k] = shared;
  }
}

const AttenuationVolume& LevelVolumes::volume(int level) const {
  const auto it = byLevel_.find(level);
  if (it == byLevel_.end()) throw InputError("level volumes: level " + std::to_string(level) + " was not prepared");
  return *it->second;
}

RayCastOptions LevelVolumes::castOptions(int level, int threads) const {
  (void)volume(level); // checks the level
  RayCastOptions o;
  o.sampling = RaySampling::VoxelPlanes;
  o.threads = threads;
  return o;
}

std::size_t LevelVolumes::memoryBytes() const {
  std::size_t total = 0;
  std::vector<const AttenuationVolume*> seen;
  for (const auto& [k, v] : byLevel_) {
    if (std::find(seen.begin(), seen.end(), v.get()) != seen.end()) continue;
    seen.push_back(v.get());
    total += v->memoryBytes();
  }
  return total;
}

} // namespace mtfn
