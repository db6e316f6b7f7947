#include "Pose/FrameLayoutGenerator.h"

#include "Core/Error.h"

#include <algorithm>
#include <random>

namespace mtfn {

FrameDefinition randomFrameLayout(const FrameLayoutSpec& s, const FrameDefinition& like, std::uint64_t seed) {
  if (s.counts.empty() || s.counts.size() != s.planeZ.size())
    throw InputError("frame generate: one sphere count per plane is needed");
  for (int c : s.counts)
    if (c < 1) throw InputError("frame generate: every plane needs at least one sphere");
  if (!(s.halfExtent > 0) || !(s.diameter > 0) || !(s.minSpacing >= s.diameter) || !(s.minCrossSpacing >= 0))
    throw InputError("frame generate: need extent > 0, diameter > 0, spacing >= diameter, cross spacing >= 0");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-s.halfExtent, s.halfExtent);
  const double zLo = *std::min_element(s.planeZ.begin(), s.planeZ.end());
  const double zHi = *std::max_element(s.planeZ.begin(), s.planeZ.end());
  // Rejection sampling, restarted when a plane fills up: dart throwing is the simplest
  // way to an irregular (non-periodic) pattern under minimum spacings.
  for (int restart = 0; restart < 2000; ++restart) {
    std::vector<Vec3> placed;
    bool failed = false;
    for (size_t k = 0; k < s.counts.size() && !failed; ++k) {
      int have = 0;
      for (int tries = 0; have < s.counts[k]; ++tries) {
        if (tries > 200 * s.counts[k]) {
          failed = true;
          break;
        }
        // 0.1 mm, as a drawing would state it.
        const Vec3 p(std::round(10 * U(rng)) / 10, std::round(10 * U(rng)) / 10, s.planeZ[k]);
        bool ok = true;
        for (const Vec3& q : placed) {
          const double dxy = (p - q).head<2>().norm();
          if (q.z() == p.z() ? dxy < s.minSpacing : dxy < s.minCrossSpacing) ok = false;
        }
        if (!ok) continue;
        placed.push_back(p);
        ++have;
      }
    }
    if (failed) continue;
    FrameDefinition f = like;
    f.fiducials.clear();
    f.name = "random layout (seed " + std::to_string(seed) + ")";
    for (size_t i = 0; i < placed.size(); ++i) {
      Fiducial fid;
      fid.id = int(i) + 1;
      fid.center = placed[i];
      fid.diameter = s.diameter;
      fid.layer = placed[i].z() > 0.5 * (zLo + zHi) ? Fiducial::Layer::Top : Fiducial::Layer::Bottom;
      f.fiducials.push_back(fid);
    }
    f.layerGap = zHi - zLo;
    return f;
  }
  throw InputError("frame generate: cannot place the spheres within +-" + std::to_string(s.halfExtent) +
                   " mm at these spacings; fewer spheres or a larger extent");
}

FrameDefinition proposeFrameLayout(const FrameLayoutSpec& spec, const FrameDefinition& like, std::uint64_t seed,
                                   const FrameCheckOptions& options, FrameCheckReport& report, int maxAttempts) {
  std::mt19937_64 seeds(seed);
  std::string last;
  for (int attempt = 0; attempt < maxAttempts; ++attempt) {
    FrameDefinition f = randomFrameLayout(spec, like, seeds());
    report = checkFrameLayout(f, options);
    if (report.ok()) return f;
    last = report.problems.front();
  }
  throw ProcessingError("frame generate: none of " + std::to_string(maxAttempts) +
                        " random layouts passed the check; the last: " + last);
}

} // namespace mtfn
