#include "Calibration/PointMatching.h"

#include "Calibration/PointRegistration.h"
#include "Core/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <tuple>

namespace mtfn {

namespace {

struct Assignment {
  std::vector<int> measuredOfDefinition;
  int count = 0;
  double sum2 = 0;
  double rms() const { return count ? std::sqrt(sum2 / count) : std::numeric_limits<double>::infinity(); }
};

/// Each definition point mapped by T takes its nearest measured point within tol; a
/// measured point wanted by two definition points goes to the closer one (greedy over
/// pairs by distance: with tol far below the point spacing there is no real conflict).
Assignment assign(const Mat4& T, const std::vector<Vec3>& measured, const std::vector<Vec3>& definition, double tol) {
  std::vector<std::tuple<double, int, int>> pairs;
  for (size_t d = 0; d < definition.size(); ++d) {
    const Vec3 x = transformPoint(T, definition[d]);
    for (size_t m = 0; m < measured.size(); ++m) {
      const double dist = (x - measured[m]).norm();
      if (dist < tol) pairs.emplace_back(dist, static_cast<int>(d), static_cast<int>(m));
    }
  }
  std::sort(pairs.begin(), pairs.end());
  Assignment a;
  a.measuredOfDefinition.assign(definition.size(), -1);
  std::vector<bool> taken(measured.size(), false);
  for (const auto& [dist, d, m] : pairs) {
    if (a.measuredOfDefinition[d] >= 0 || taken[m]) continue;
    a.measuredOfDefinition[d] = m;
    taken[m] = true;
    ++a.count;
    a.sum2 += dist * dist;
  }
  return a;
}

bool better(const Assignment& a, const Assignment& b) {
  return a.count != b.count ? a.count > b.count : a.sum2 < b.sum2;
}

/// Definition points paired differently by two assignments. Hypotheses of the same pose
/// from different triangles can differ in a point near the tolerance; a genuinely
/// different pose re-pairs at least 3 points (3 pairs fix a rigid pose).
int pairsDiffering(const Assignment& a, const Assignment& b) {
  int n = 0;
  for (size_t d = 0; d < a.measuredOfDefinition.size(); ++d)
    if (a.measuredOfDefinition[d] != b.measuredOfDefinition[d]) ++n;
  return n;
}

} // namespace

PointMatchResult matchPointSets(const std::vector<Vec3>& measured, const std::vector<Vec3>& definition,
                                const PointMatchOptions& o) {
  const int M = static_cast<int>(measured.size()), N = static_cast<int>(definition.size());
  for (const Vec3& p : measured)
    if (!p.allFinite()) throw InputError("point matching: a measured point is not finite");
  for (const Vec3& p : definition)
    if (!p.allFinite()) throw InputError("point matching: a definition point is not finite");
  if (N < 3) throw InputError("point matching: the definition has fewer than 3 points");
  if (M > o.maxMeasured)
    throw InputError("point matching: " + std::to_string(M) + " candidate points, more than the " +
                     std::to_string(o.maxMeasured) + " the search accepts (the extraction found too many objects)");
  const int minMatched =
      o.minMatched > 0 ? std::min(o.minMatched, N) : std::min(N, std::max(4, static_cast<int>(std::ceil(0.75 * N))));
  const double tol = o.inlierToleranceMm;
  if (M < minMatched) {
    std::ostringstream s;
    s << "point matching: only " << M << " candidate points for a definition of " << N << " (at least " << minMatched
      << " must be found)";
    throw ProcessingError(s.str());
  }

  std::vector<std::vector<double>> dd(N, std::vector<double>(N));
  for (int a = 0; a < N; ++a)
    for (int b = 0; b < N; ++b) dd[a][b] = (definition[a] - definition[b]).norm();

  // Hypotheses from every well-shaped measured triangle against every definition triangle
  // of the same side lengths (within 2 tol: both sides carry errors).
  struct Hypothesis {
    Mat4 T;
    Assignment a;
  };
  std::vector<Hypothesis> good; // those matching at least minMatched points
  Hypothesis best{Mat4::Identity(), Assignment{}};
  const double sideTol = 2 * tol, minSide = 4 * tol;
  const std::vector<double> w3(3, 1.0);
  for (int i = 0; i < M; ++i)
    for (int j = i + 1; j < M; ++j)
      for (int k = j + 1; k < M; ++k) {
        const Vec3 &pi = measured[i], &pj = measured[j], &pk = measured[k];
        const double sij = (pi - pj).norm(), sjk = (pj - pk).norm(), sik = (pi - pk).norm();
        if (std::min({sij, sjk, sik}) < minSide) continue;
        // Smallest height of the triangle: a flat triangle gives an ill-determined pose.
        const double area2 = (pj - pi).cross(pk - pi).norm();
        if (area2 / std::max({sij, sjk, sik}) < minSide / 2) continue;
        for (int a = 0; a < N; ++a)
          for (int b = 0; b < N; ++b) {
            if (b == a || std::abs(dd[a][b] - sij) > sideTol) continue;
            for (int c = 0; c < N; ++c) {
              if (c == a || c == b || std::abs(dd[b][c] - sjk) > sideTol || std::abs(dd[a][c] - sik) > sideTol)
                continue;
              Mat4 T;
              if (!fitRigid({definition[a], definition[b], definition[c]}, {pi, pj, pk}, w3, T)) continue;
              Assignment as = assign(T, measured, definition, tol);
              if (as.count >= minMatched) good.push_back({T, as});
              if (better(as, best.a)) best = {T, std::move(as)};
            }
          }
      }

  auto missingList = [&](const std::vector<int>& mOfD) {
    std::ostringstream s;
    bool first = true;
    for (int d = 0; d < N; ++d)
      if (mOfD[d] < 0) {
        s << (first ? "" : ", ") << (d < static_cast<int>(o.labels.size()) ? o.labels[d] : d + 1);
        first = false;
      }
    return s.str();
  };

  if (best.a.count < minMatched) {
    std::ostringstream s;
    s << "point matching: no rigid placement of the definition explains at least " << minMatched << " of the " << M
      << " candidate points within " << tol << " mm (best: " << best.a.count
      << "); wrong definition, wrong expected size/HU, or a deformed phantom?";
    throw ProcessingError(s.str());
  }
  for (const Hypothesis& h : good)
    if (h.a.count >= best.a.count && pairsDiffering(h.a, best.a) >= 3) {
      std::ostringstream s;
      s << "point matching: two different poses of the definition each explain " << best.a.count
        << " points; the configuration is ambiguous (too few points found, or a symmetric definition)";
      throw ProcessingError(s.str());
    }

  // Refine: least squares on all pairs, then re-assign with the refined pose until stable.
  Mat4 T = best.T;
  Assignment as = best.a;
  for (int it = 0; it < 5; ++it) {
    std::vector<Vec3> from, to;
    for (int d = 0; d < N; ++d)
      if (as.measuredOfDefinition[d] >= 0) {
        from.push_back(definition[d]);
        to.push_back(measured[as.measuredOfDefinition[d]]);
      }
    PointRegistrationOptions ro;
    ro.leaveOneOut = false;
    T = registerPoints(from, to, {}, ro).movingToFixed;
    Assignment next = assign(T, measured, definition, tol);
    if (next.measuredOfDefinition == as.measuredOfDefinition) break;
    as = std::move(next);
  }
  if (as.count < minMatched) {
    std::ostringstream s;
    s << "point matching: after refinement only " << as.count << " definition points are matched (at least "
      << minMatched << " needed); unmatched definition points: " << missingList(as.measuredOfDefinition);
    throw ProcessingError(s.str());
  }

  PointMatchResult r;
  r.definitionToMeasured = T;
  r.measuredOfDefinition = as.measuredOfDefinition;
  r.definitionOfMeasured.assign(M, -1);
  r.residualsMm.assign(N, std::numeric_limits<double>::quiet_NaN());
  double sum2 = 0;
  for (int d = 0; d < N; ++d) {
    const int m = as.measuredOfDefinition[d];
    if (m < 0) continue;
    r.definitionOfMeasured[m] = d;
    r.residualsMm[d] = (transformPoint(T, definition[d]) - measured[m]).norm();
    sum2 += r.residualsMm[d] * r.residualsMm[d];
    ++r.matched;
  }
  r.rmsMm = std::sqrt(sum2 / r.matched);
  if (r.rmsMm > o.maxRmsMm) {
    std::ostringstream s;
    s.precision(3);
    s << "point matching: the best placement of the definition fits " << r.matched << " points with an RMS of "
      << r.rmsMm << " mm, above the " << o.maxRmsMm << " mm accepted (a deformed phantom or a wrong definition?)";
    throw ProcessingError(s.str());
  }
  return r;
}

} // namespace mtfn
