#include "BenchSupport.h"

#include "Phantom/PhantomGenerator.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <ctime>

namespace mtfn::cli {

double peakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0; // Linux reports KiB
}

double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * double(ts.tv_sec) + 1e-6 * double(ts.tv_nsec);
}

Stats summarise(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  Stats s;
  s.n = static_cast<int>(ms.size());
  if (ms.empty()) return s;
  s.median = ms.size() % 2 ? ms[ms.size() / 2] : 0.5 * (ms[ms.size() / 2 - 1] + ms[ms.size() / 2]);
  s.p90 = ms[std::min(ms.size() - 1, static_cast<size_t>(std::ceil(0.9 * ms.size())) - 1)];
  return s;
}

VolumeF paperPhantom() {
  PhantomGrid g;
  g.size = {365, 280, 797};
  g.spacing = Vec3(0.8, 0.8, 0.5);
  g.supersampling = 2;
  VolumeF v = generateTorsoPhantom(g);
  for (float& x : v.voxels) x = std::round(std::clamp(x, -32768.0f, 32767.0f));
  return v;
}

} // namespace mtfn::cli
