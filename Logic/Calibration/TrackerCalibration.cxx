#include "Calibration/TrackerCalibration.h"

#include "Calibration/PointMatching.h"
#include "Core/Error.h"
#include "Core/Format.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace mtfn {

namespace {

double medianDiameter(const std::vector<DefinitionSphere>& s) {
  std::vector<double> d;
  for (const auto& x : s) d.push_back(x.diameter);
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

SphereExtractionOptions windowed(double nominalHU, double diameter, const std::optional<std::pair<double, double>>& w) {
  SphereExtractionOptions o = sphereOptionsFor(nominalHU, diameter);
  if (w) {
    o.expectedLowHU = w->first;
    o.expectedHighHU = w->second;
  }
  return o;
}

/// Numbers in messages, 2 decimals unless asked otherwise.
std::string fmt(double x, int decimals = 2) { return formatFixed(x, decimals); }

} // namespace

PyramidInFG locatePyramidInFG(const VolumeF& ct, const FrameDefinition& frame, const PyramidDefinition& pyramid,
                              const PyramidLocationOptions& o) {
  if (frame.fiducials.size() < 3) throw InputError("frame definition has fewer than 3 fiducials");
  if (pyramid.spheres.size() < 3) throw InputError("pyramid definition has fewer than 3 spheres");
  PyramidInFG r;
  const auto fids = frameSpheres(frame);
  try {
    r.fiducials = identifySpheres(ct, fids, windowed(frame.fiducialHU, medianDiameter(fids), o.fiducialWindowHU),
                                  o.fiducialMatch);
  } catch (const ProcessingError& e) {
    throw ProcessingError(std::string("frame fiducials (aluminium) in the CT: ") + e.what());
  }
  r.ctToFG = invertRigid(r.fiducials.definitionToCT);

  // Protocol order: ascending sphere id.
  std::vector<DefinitionSphere> spheres = pyramidSpheres(pyramid);
  std::sort(spheres.begin(), spheres.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  try {
    r.spheres = identifySpheres(ct, spheres, windowed(pyramid.sphereHU, medianDiameter(spheres), o.sphereWindowHU),
                                o.sphereMatch);
  } catch (const ProcessingError& e) {
    throw ProcessingError(std::string("pyramid spheres (acetal) in the CT: ") + e.what());
  }
  for (size_t k = 0; k < spheres.size(); ++k) {
    r.ids.push_back(spheres[k].id);
    const Vec3& c = r.spheres.centroidOfDefinition[k];
    r.found.push_back(c.allFinite());
    r.centersFG.push_back(c.allFinite() ? transformPoint(r.ctToFG, c) : c);
  }
  return r;
}

DistanceCheck checkDistanceConsistency(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                       const std::vector<int>& ids, double tol) {
  const size_t n = a.size();
  if (b.size() != n || ids.size() != n)
    throw InputError("distance check: the point sets are not paired (sizes differ)");
  DistanceCheck c;
  c.medianDisagreementMm.assign(n, 0.0);
  if (n < 3) return c;
  std::vector<std::vector<double>> diff(n);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j)
      if (i != j) {
        const double d = std::abs((a[i] - a[j]).norm() - (b[i] - b[j]).norm());
        diff[i].push_back(d);
        c.maxDisagreementMm = std::max(c.maxDisagreementMm, d);
      }
  std::vector<std::pair<double, int>> wrong;
  for (size_t i = 0; i < n; ++i) {
    std::vector<double>& v = diff[i];
    std::sort(v.begin(), v.end());
    const size_t m = v.size();
    c.medianDisagreementMm[i] = m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
    if (c.medianDisagreementMm[i] > tol) wrong.emplace_back(c.medianDisagreementMm[i], ids[i]);
  }
  if (!wrong.empty()) {
    std::sort(wrong.rbegin(), wrong.rend());
    std::ostringstream s;
    s << "the stylus points do not match the CT spheres: sphere" << (wrong.size() > 1 ? "s " : " ");
    for (size_t k = 0; k < wrong.size(); ++k)
      s << (k ? ", " : "") << wrong[k].second << " (median distance disagreement " << fmt(wrong[k].first) << " mm)";
    s << (wrong.size() > 1 ? " look" : " looks") << " wrong (tolerance " << fmt(tol)
      << " mm); were the spheres digitised in protocol order (ascending id), each at its centre divot?";
    throw ProcessingError(s.str());
  }
  return c;
}

TrackerCalibrationResult calibrateTracker(const std::vector<Vec3>& mt, const std::vector<Vec3>& fg,
                                          const std::vector<int>& ids, const TrackerCalibrationOptions& o) {
  if (mt.size() != fg.size() || ids.size() != mt.size())
    throw InputError("tracker calibration: " + std::to_string(mt.size()) + " stylus points for " +
                     std::to_string(fg.size()) + " spheres");
  if (mt.size() < 3)
    throw InputError("tracker calibration needs at least 3 sphere/stylus pairs (got " + std::to_string(mt.size()) +
                     ")");
  TrackerCalibrationResult r;
  r.ids = ids;
  r.trackerPoints = mt;
  r.fgPoints = fg;
  r.distances = checkDistanceConsistency(mt, fg, ids, o.distanceToleranceMm);
  r.fit = registerPoints(mt, fg, {}, o.registration);
  r.trackerToFG = r.fit.movingToFixed;
  if (r.fit.freMm > o.maxFreMm) r.flags.push_back("fre_high");
  if (r.fit.scaleSuspicious) r.flags.push_back("scale_far_from_1");
  return r;
}

void pairWithSpheres(const std::vector<Vec3>& stylus, const PyramidInFG& p, std::vector<Vec3>& mt,
                     std::vector<Vec3>& fg, std::vector<int>& ids, std::vector<int>* dropped) {
  if (stylus.size() != p.ids.size())
    throw InputError("tracker calibration: " + std::to_string(stylus.size()) + " stylus points, but the pyramid has " +
                     std::to_string(p.ids.size()) + " spheres (one point per sphere, ascending id order)");
  mt.clear();
  fg.clear();
  ids.clear();
  if (dropped) dropped->clear();
  for (size_t k = 0; k < stylus.size(); ++k) {
    if (!p.found[k] || !stylus[k].allFinite()) {
      if (dropped) dropped->push_back(p.ids[k]);
      continue;
    }
    mt.push_back(stylus[k]);
    fg.push_back(p.centersFG[k]);
    ids.push_back(p.ids[k]);
  }
}

std::vector<Vec3> tipPositions(const std::vector<Mat4>& stylusToTracker, const Vec3& tip) {
  std::vector<Vec3> p;
  p.reserve(stylusToTracker.size());
  for (const Mat4& T : stylusToTracker) p.push_back(transformPoint(T, tip));
  return p;
}

std::vector<Vec3> dwellsForSpheres(const std::vector<Dwell>& dwells, const PyramidInFG& p, std::vector<int>* ignored) {
  const size_t n = p.ids.size();
  if (ignored) ignored->clear();
  if (dwells.size() == n) {
    std::vector<Vec3> out;
    for (const Dwell& d : dwells) out.push_back(d.positionMm);
    return out;
  }
  if (dwells.size() < n) {
    std::ostringstream s;
    s << "tracker calibration: the recording has " << dwells.size() << " stylus dwells, but the pyramid has " << n
      << " spheres (hold the stylus still on each sphere for at least the minimum dwell time)";
    throw ProcessingError(s.str());
  }
  // More dwells than spheres: pauses off the pyramid. Identify the sphere dwells by their
  // geometry instead of their order.
  std::vector<Vec3> measured, definition;
  std::vector<size_t> foundIndex;
  for (const Dwell& d : dwells) measured.push_back(d.positionMm);
  PointMatchOptions mo;
  for (size_t k = 0; k < n; ++k)
    if (p.found[k]) {
      definition.push_back(p.centersFG[k]);
      foundIndex.push_back(k);
      mo.labels.push_back(p.ids[k]);
    }
  PointMatchResult m;
  try {
    m = matchPointSets(measured, definition, mo);
  } catch (const ProcessingError& e) {
    throw ProcessingError("tracker calibration: " + std::to_string(dwells.size()) + " dwells for " + std::to_string(n) +
                          " spheres, and they could not be identified by their geometry: " + e.what());
  }
  std::vector<Vec3> out(n, Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  for (size_t d = 0; d < definition.size(); ++d)
    if (m.measuredOfDefinition[d] >= 0) out[foundIndex[d]] = measured[m.measuredOfDefinition[d]];
  if (ignored)
    for (size_t k = 0; k < measured.size(); ++k)
      if (m.definitionOfMeasured[k] < 0) ignored->push_back(static_cast<int>(k));
  return out;
}

} // namespace mtfn
