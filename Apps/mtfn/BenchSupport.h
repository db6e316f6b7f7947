#pragma once
// What the benchmarks share (Docs/Formats.md "Benchmark JSON lines"): robust summaries of timings,
// the process's peak memory, the paper-sized phantom CT.
#include "Volume/Volume.h"

#include <vector>

namespace mtfn::cli {

/// Peak resident set size of this process so far, MB.
double peakRssMb();

/// CPU time of the whole process so far (all threads), ms: on a loaded machine it moves far
/// less than the wall clock, so benchmarks print it beside wall times.
double processCpuMs();

struct Stats {
  double median = 0, p90 = 0;
  int n = 0;
};
/// Median and 90th percentile (nearest rank) of a non-empty sample.
Stats summarise(std::vector<double> values);

/// The benchmark CT when none is given: the project's torso phantom on the paper's grid
/// (365 x 280 x 797 voxels of 0.8 x 0.8 x 0.5 mm), rounded to integral HU (int16 range).
VolumeF paperPhantom();

} // namespace mtfn::cli
