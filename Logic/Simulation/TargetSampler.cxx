#include "Simulation/TargetSampler.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace mtfn {

bool projectsInsideView(const CArmCamera& cam, const Mat4& patientToSource, const Vec3& p, double margin) {
  const Vec3 s = transformPoint(patientToSource, p);
  if (s.z() <= 0) return false;
  const Vec2 uv = cam.project(s);
  const double mu = margin * cam.width(), mv = margin * cam.height();
  return uv.x() >= mu && uv.y() >= mv && uv.x() <= cam.width() - 1 - mu && uv.y() <= cam.height() - 1 - mv;
}

std::vector<Vec3> sampleBoneTargets(const VolumeF& ct, const CArmCamera& cam, const Mat4& patientToSource, int count,
                                    double minHU, std::uint64_t seed) {
  if (count <= 0 || ct.voxels.empty()) return {};
  auto hu = [&](const Vec3& p) -> float {
    const Vec3 c = ct.continuousIndex(p);
    const int i = int(std::lround(c.x())), j = int(std::lround(c.y())), k = int(std::lround(c.z()));
    if (i < 0 || j < 0 || k < 0 || i >= ct.size[0] || j >= ct.size[1] || k >= ct.size[2])
      return -std::numeric_limits<float>::infinity();
    return ct.at(i, j, k);
  };
  // Candidates on a lattice of about 4 mm, so the search costs little on any CT.
  std::array<int, 3> stride;
  for (int a = 0; a < 3; ++a) stride[a] = std::max(1, int(std::lround(4.0 / ct.spacing[a])));
  std::vector<Vec3> candidates;
  for (int k = 0; k < ct.size[2]; k += stride[2])
    for (int j = 0; j < ct.size[1]; j += stride[1])
      for (int i = 0; i < ct.size[0]; i += stride[0]) {
        if (ct.at(i, j, k) < minHU) continue;
        const Vec3 p = ct.physicalPoint(Vec3(i, j, k));
        bool solid = true;
        for (int a = 0; a < 3 && solid; ++a)
          for (double sgn : {-2.0, 2.0}) solid = solid && hu(p + sgn * ct.direction.col(a)) >= minHU;
        if (!solid) continue;
        if (projectsInsideView(cam, patientToSource, p)) candidates.push_back(p);
      }
  if (candidates.empty()) return {};
  // Farthest-point sampling from a seeded first pick.
  std::mt19937_64 rng(seed);
  std::vector<Vec3> out{candidates[std::uniform_int_distribution<size_t>(0, candidates.size() - 1)(rng)]};
  std::vector<double> dist(candidates.size(), std::numeric_limits<double>::infinity());
  while (static_cast<int>(out.size()) < count) {
    size_t best = 0;
    for (size_t n = 0; n < candidates.size(); ++n) {
      dist[n] = std::min(dist[n], (candidates[n] - out.back()).squaredNorm());
      if (dist[n] > dist[best]) best = n;
    }
    if (dist[best] <= 0) break; // every candidate taken
    out.push_back(candidates[best]);
  }
  return out;
}

} // namespace mtfn
