#pragma once
// Stylus dwells in a tracked recording: the user rests the stylus tip on each pyramid
// sphere in turn, holding still for a moment, and moves in between. A sample is "still"
// when the tip positions within +-window/2 s around it have an RMS distance from their
// mean below stillRmsMm (moving at speed v gives v * window / sqrt(12), so the defaults
// call anything below ~3.5 mm/s still, while tracker jitter of 0.2 mm per axis gives
// ~0.35 mm). Consecutive still samples with no time gap above the window form a run;
// runs lasting at least minDurationS are dwells. A dwell's position is robust to the
// arrival and departure samples at its ends: the per-axis median, then the mean of the
// samples within 2 stillRmsMm of it. Units: mm, s.
#include "Geometry/RigidTransform.h"

#include <string>
#include <vector>

namespace mtfn {

struct DwellOptions {
  double windowS = 0.5;
  double stillRmsMm = 0.5;
  double minDurationS = 1.0;
};

struct Dwell {
  double startS = 0, endS = 0; ///< first and last still sample
  Vec3 positionMm{0, 0, 0};    ///< robust mean tip position
  double rmsMm = 0;            ///< RMS distance of the averaged samples from the position
  int samples = 0;             ///< samples averaged
};

/// Dwells in time order. `timestamps` must be non-decreasing (InputError otherwise) and
/// as many as `points`.
std::vector<Dwell> findDwells(const std::vector<double>& timestamps, const std::vector<Vec3>& points,
                              const DwellOptions& options = {});

} // namespace mtfn
