#include "Calibration/DwellDetection.h"

#include "Core/Error.h"

#include <algorithm>
#include <cmath>

namespace mtfn {

namespace {

Dwell summarise(const std::vector<double>& t, const std::vector<Vec3>& p, size_t a, size_t b, double radius) {
  Dwell d;
  d.startS = t[a];
  d.endS = t[b];
  Vec3 median;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> v;
    for (size_t k = a; k <= b; ++k) v.push_back(p[k][axis]);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    median[axis] = v[v.size() / 2];
  }
  Vec3 sum = Vec3::Zero();
  for (size_t k = a; k <= b; ++k)
    if ((p[k] - median).norm() <= radius) {
      sum += p[k];
      ++d.samples;
    }
  d.positionMm = d.samples ? Vec3(sum / d.samples) : median;
  if (!d.samples) d.samples = 1;
  double s2 = 0;
  int n = 0;
  for (size_t k = a; k <= b; ++k)
    if ((p[k] - median).norm() <= radius) {
      s2 += (p[k] - d.positionMm).squaredNorm();
      ++n;
    }
  d.rmsMm = n ? std::sqrt(s2 / n) : 0.0;
  return d;
}

} // namespace

std::vector<Dwell> findDwells(const std::vector<double>& t, const std::vector<Vec3>& p, const DwellOptions& o) {
  if (t.size() != p.size())
    throw InputError("dwell detection: " + std::to_string(t.size()) + " timestamps for " + std::to_string(p.size()) +
                     " positions");
  if (!(o.windowS > 0) || !(o.stillRmsMm > 0) || !(o.minDurationS >= 0))
    throw InputError("dwell detection: window, still RMS and minimum duration must be positive");
  const size_t n = t.size();
  for (size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t[k]) || !p[k].allFinite())
      throw InputError("dwell detection: sample " + std::to_string(k) + " is not finite");
    if (k && t[k] < t[k - 1]) throw InputError("dwell detection: timestamps decrease at sample " + std::to_string(k));
  }
  // Centred window [t_k - w/2, t_k + w/2], two moving pointers.
  std::vector<bool> still(n, false);
  size_t lo = 0, hi = 0;
  for (size_t k = 0; k < n; ++k) {
    while (t[lo] < t[k] - o.windowS / 2) ++lo;
    while (hi + 1 < n && t[hi + 1] <= t[k] + o.windowS / 2) ++hi;
    const size_t m = hi - lo + 1;
    if (m < 3) continue; // too few samples to call it still
    Vec3 mean = Vec3::Zero();
    for (size_t j = lo; j <= hi; ++j) mean += p[j];
    mean /= static_cast<double>(m);
    double s2 = 0;
    for (size_t j = lo; j <= hi; ++j) s2 += (p[j] - mean).squaredNorm();
    still[k] = std::sqrt(s2 / m) < o.stillRmsMm;
  }
  std::vector<Dwell> dwells;
  for (size_t k = 0; k < n;) {
    if (!still[k]) {
      ++k;
      continue;
    }
    size_t e = k;
    while (e + 1 < n && still[e + 1] && t[e + 1] - t[e] <= o.windowS) ++e;
    if (t[e] - t[k] >= o.minDurationS) dwells.push_back(summarise(t, p, k, e, 2 * o.stillRmsMm));
    k = e + 1;
  }
  return dwells;
}

} // namespace mtfn
