#include "Pose/FiducialMatcher.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Pose/FramePlanes.h"
#include "Pose/Hungarian.h"
#include "Pose/PnP.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mtfn {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Prediction {
  std::vector<Vec2> uv;
  std::vector<double> diameter; ///< expected apparent diameter, px
  std::vector<char> visible;    ///< in front of the source
};

Prediction predict(const FrameDefinition& frame, const CArmCamera& cam, const Mat4& T) {
  Prediction p;
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  for (const Fiducial& fid : frame.fiducials) {
    const Vec3 x = transformPoint(T, fid.center);
    const bool ok = x.z() > fid.diameter;
    p.visible.push_back(ok);
    p.uv.push_back(ok ? cam.project(x) : Vec2(kInf, kInf));
    p.diameter.push_back(ok ? fid.diameter * f / x.z() : 1.0);
  }
  return p;
}

/// Hungarian assignment of detections to predictions, after shifting the predictions by
/// `offset` (px). Cost: squared distance in expected diameters plus the size mismatch.
std::vector<int> assign(const std::vector<FiducialDetection>& dets, const Prediction& pred, const Vec2& offset,
                        const FiducialMatchOptions& o) {
  Eigen::MatrixXd C(dets.size(), pred.uv.size());
  for (size_t i = 0; i < dets.size(); ++i)
    for (size_t j = 0; j < pred.uv.size(); ++j) {
      if (!pred.visible[j]) {
        C(i, j) = kInf;
        continue;
      }
      const double d = pred.diameter[j];
      const double dist = (dets[i].uv - (pred.uv[j] + offset)).norm() / d;
      const double size = (dets[i].diameterPx - d) / d;
      C(i, j) = dist > o.gateDiameters ? kInf : dist * dist + o.sizeWeight * size * size;
    }
  // Leaving a detection out costs as much as a pair at the gate: a spurious blob is not
  // worth shifting a chain of genuine pairs for.
  return solveAssignment(C, o.gateDiameters * o.gateDiameters);
}

/// The 2D shift that brings the most predictions within `tol` expected diameters of a
/// detection (candidates: every detection-prediction difference).
Vec2 bestOffset(const std::vector<FiducialDetection>& dets, const Prediction& pred, double tol) {
  Vec2 best = Vec2::Zero();
  int bestCount = -1;
  double bestErr = kInf;
  for (const auto& d : dets)
    for (size_t j = 0; j < pred.uv.size(); ++j) {
      if (!pred.visible[j]) continue;
      const Vec2 off = d.uv - pred.uv[j];
      int count = 0;
      double err = 0;
      for (size_t k = 0; k < pred.uv.size(); ++k) {
        if (!pred.visible[k]) continue;
        double nearest = kInf;
        for (const auto& e : dets) nearest = std::min(nearest, (e.uv - pred.uv[k] - off).norm());
        if (nearest < tol * pred.diameter[k]) {
          ++count;
          err += nearest;
        }
      }
      if (count > bestCount || (count == bestCount && err < bestErr)) {
        bestCount = count;
        bestErr = err;
        best = off;
      }
    }
  return best;
}

/// Least-squares 2D similarity (Umeyama) taking `from` onto `to`, as a 3x3 matrix.
Mat3 fitSimilarity2D(const std::vector<Vec2>& from, const std::vector<Vec2>& to) {
  Vec2 mf = Vec2::Zero(), mt = Vec2::Zero();
  for (size_t n = 0; n < from.size(); ++n) {
    mf += from[n];
    mt += to[n];
  }
  mf /= from.size();
  mt /= to.size();
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  double var = 0;
  for (size_t n = 0; n < from.size(); ++n) {
    H += (to[n] - mt) * (from[n] - mf).transpose();
    var += (from[n] - mf).squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix2d D = Eigen::Matrix2d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(1, 1) = -1;
  const Eigen::Matrix2d R = svd.matrixU() * D * svd.matrixV().transpose();
  const double scale = var > 0 ? (svd.singularValues().asDiagonal() * D).trace() / var : 1.0;
  Mat3 S = Mat3::Identity();
  S.topLeftCorner<2, 2>() = scale * R;
  S.topRightCorner<2, 1>() = mt - scale * R * mf;
  return S;
}

struct Pairs {
  std::vector<int> det, fid;
};

Pairs toPairs(const std::vector<int>& a) {
  Pairs p;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] >= 0) {
      p.det.push_back(static_cast<int>(i));
      p.fid.push_back(a[i]);
    }
  return p;
}

/// PnP on the pairs, trimmed: pairs whose residual exceeds max(outlierPx, 2.5 x the
/// median residual) are dropped and the pose refitted (a spurious blob assigned to a
/// missing sphere would otherwise pull a least-squares pose by tens of pixels).
/// `pairs` keeps the pairs used.
bool fitPose(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame, const CArmCamera& cam,
             Pairs& pairs, PnPResult& out, double outlierPx) {
  for (int round = 0; round < 4; ++round) {
    if (pairs.det.size() < 4) return false;
    std::vector<Vec2> uv;
    std::vector<Vec3> X;
    for (size_t n = 0; n < pairs.det.size(); ++n) {
      uv.push_back(dets[pairs.det[n]].uv);
      X.push_back(frame.fiducials[pairs.fid[n]].center);
    }
    try {
      out = solvePnP(uv, X, cam);
    } catch (const ProcessingError&) { return false; }
    std::vector<double> res(uv.size());
    for (size_t n = 0; n < uv.size(); ++n) res[n] = (cam.project(out.XToSource, X[n]) - uv[n]).norm();
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double gate = std::max(outlierPx, 2.5 * sorted[sorted.size() / 2]);
    Pairs kept;
    for (size_t n = 0; n < res.size(); ++n)
      if (res[n] <= gate) {
        kept.det.push_back(pairs.det[n]);
        kept.fid.push_back(pairs.fid[n]);
      }
    if (kept.det.size() == pairs.det.size()) return true;
    pairs = kept;
  }
  return pairs.det.size() >= 4;
}

/// Starting poses from a few pairs: one layer only is a plane, whose two mirror-tilted
/// poses (IPPE) both go forward, plus the prior refined on the pairs when there is one.
std::vector<Mat4> initialPoses(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                               const CArmCamera& cam, const Pairs& pairs, const Mat4* prior,
                               const std::vector<int>& planeOf) {
  std::vector<Mat4> out;
  if (pairs.det.size() < 4) return out;
  std::vector<Vec2> uv;
  std::vector<Vec3> X;
  bool planar = true;
  for (size_t n = 0; n < pairs.det.size(); ++n) {
    uv.push_back(dets[pairs.det[n]].uv);
    X.push_back(frame.fiducials[pairs.fid[n]].center);
    planar = planar && planeOf[pairs.fid[n]] >= 0 && planeOf[pairs.fid[n]] == planeOf[pairs.fid[0]];
  }
  try {
    if (planar) {
      for (const PnPResult& r : solvePlanarPnP(uv, X, cam)) out.push_back(r.XToSource);
    } else {
      out.push_back(solvePnP(uv, X, cam).XToSource);
    }
  } catch (const ProcessingError&) {}
  if (prior) {
    try {
      out.push_back(refinePnP(uv, X, cam, *prior).XToSource);
    } catch (const ProcessingError&) {}
  }
  return out;
}

/// Predict-and-assign iterations from a pose; then drop pairs that reproject badly.
FiducialMatch refineFrom(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                         const CArmCamera& cam, Mat4 T, const FiducialMatchOptions& o) {
  FiducialMatch result;
  std::vector<int> previous;
  PnPResult pose;
  Pairs pairs; // the pairs the current pose was fitted on
  bool have = false;
  for (int it = 0; it < o.maxIterations; ++it) {
    const Prediction pred = predict(frame, cam, T);
    const std::vector<int> a = assign(dets, pred, Vec2::Zero(), o);
    if (have && a == previous) break;
    previous = a;
    Pairs used = toPairs(a);
    PnPResult p;
    if (!fitPose(dets, frame, cam, used, p, o.outlierPx)) break;
    pose = p;
    pairs = used;
    have = true;
    T = p.XToSource;
  }
  if (!have) return result;
  // Final assignment in pixels: gate at max(outlierPx, 4 robust sigma of the residuals)
  // (median-based, so outliers cannot widen their own gate), refit, until stable.
  for (int round = 0; round < 4; ++round) {
    std::vector<double> res;
    for (size_t n = 0; n < pairs.det.size(); ++n)
      res.push_back((cam.project(pose.XToSource, frame.fiducials[pairs.fid[n]].center) - dets[pairs.det[n]].uv).norm());
    std::nth_element(res.begin(), res.begin() + res.size() / 2, res.end());
    const double gate = std::max(o.outlierPx, 4 * 1.4826 * res[res.size() / 2]);
    const Prediction pred = predict(frame, cam, pose.XToSource);
    Eigen::MatrixXd C(dets.size(), pred.uv.size());
    for (size_t i = 0; i < dets.size(); ++i)
      for (size_t j = 0; j < pred.uv.size(); ++j) {
        // Capped at a quarter of the blob's diameter: a wrong pose must not keep its pairs
        // by widening the gate to its own large residuals.
        // The size must agree too (layers differ by ~10%, detection by a few %): a spurious
        // blob where a missing sphere should be is usually the wrong size.
        const double d = (dets[i].uv - pred.uv[j]).norm();
        const bool sizeOk = std::abs(dets[i].diameterPx - pred.diameter[j]) <= o.maxSizeError * pred.diameter[j];
        C(i, j) = pred.visible[j] && sizeOk && d <= std::min(gate, 0.25 * pred.diameter[j]) ? d * d : kInf;
      }
    Pairs next = toPairs(solveAssignment(C, gate * gate));
    PnPResult p;
    if (!fitPose(dets, frame, cam, next, p, o.outlierPx)) return result;
    const bool same = next.det == pairs.det && next.fid == pairs.fid;
    pairs = next;
    pose = p;
    if (same) break;
  }
  result.detection = pairs.det;
  result.fiducial = pairs.fid;
  result.FGToSource = pose.XToSource;
  result.rmsPx = pose.rmsPx;
  return result;
}

bool better(const FiducialMatch& a, const FiducialMatch& b) {
  if (a.size() != b.size()) return a.size() > b.size();
  return a.rmsPx < b.rmsPx;
}

/// Pairs of `a` that disagree with `b`: their detection has another label in b, or their
/// fiducial another detection.
size_t conflicts(const FiducialMatch& a, const FiducialMatch& b) {
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j)
      if ((a.detection[i] == b.detection[j]) != (a.fiducial[i] == b.fiducial[j])) {
        ++n;
        break;
      }
  return n;
}

/// Another labelling, not the same one refined to a pair more or less: at least half of
/// its pairs (and two) contradict the other.
bool distinct(const FiducialMatch& a, const FiducialMatch& b) {
  const size_t c = conflicts(a, b);
  return c >= 2 && 2 * c >= a.size();
}

/// The best labelling found so far and the best one distinct from it (the runner-up that
/// says how ambiguous the answer is).
struct Candidates {
  FiducialMatch best, alternative;
  void consider(const FiducialMatch& r) {
    if (r.size() < 4) return;
    if (best.size() == 0) {
      best = r;
      return;
    }
    if (better(r, best)) {
      if (distinct(best, r) && (alternative.size() == 0 || better(best, alternative))) alternative = best;
      best = r;
      if (alternative.size() && !distinct(alternative, best)) alternative = FiducialMatch();
    } else if (distinct(r, best) && (alternative.size() == 0 || better(r, alternative))) {
      alternative = r;
    }
  }
};

/// refineFrom each start (on the available cores: they are independent), then offer each
/// result in the starts' order, so the thread count changes nothing.
void refineAll(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame, const CArmCamera& cam,
               const std::vector<Mat4>& starts, const FiducialMatchOptions& o, Candidates& c) {
  std::vector<FiducialMatch> m(starts.size());
  parallelFor(
      static_cast<long>(starts.size()), o.threads,
      [&](long b, long e) {
        for (long i = b; i < e; ++i) m[i] = refineFrom(dets, frame, cam, starts[i], o);
      },
      1);
  for (const FiducialMatch& r : m) c.consider(r);
}

/// The planes of the layout and each fiducial's plane (-1: none).
struct Layout {
  std::vector<FiducialPlane> planes;
  std::vector<int> planeOf;
  std::vector<Vec2> inPlane; ///< each fiducial's coordinates in its plane (mm)
};

Layout layoutOf(const FrameDefinition& frame) {
  Layout l;
  l.planes = fiducialPlanes(frame);
  l.planeOf.assign(frame.fiducials.size(), -1);
  l.inPlane.assign(frame.fiducials.size(), Vec2::Zero());
  for (size_t k = 0; k < l.planes.size(); ++k)
    for (int m : l.planes[k].members) {
      l.planeOf[m] = int(k);
      l.inPlane[m] = l.planes[k].coordinates(frame.fiducials[m].center);
    }
  return l;
}

/// Fiducials whose prediction under T has a detection of about its size within a quarter
/// of its diameter: how much of the image a starting pose explains before any refinement.
int explainedBlobs(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame, const CArmCamera& cam,
                   const Mat4& T) {
  const Prediction pred = predict(frame, cam, T);
  int n = 0;
  for (size_t j = 0; j < pred.uv.size(); ++j) {
    if (!pred.visible[j]) continue;
    for (const auto& d : dets)
      if ((d.uv - pred.uv[j]).norm() <= 0.25 * pred.diameter[j] &&
          std::abs(d.diameterPx - pred.diameter[j]) <= 0.25 * pred.diameter[j]) {
        ++n;
        break;
      }
  }
  return n;
}

} // namespace

namespace {

/// Twelve or more spheres explained to a pixel and a half, or nearly every detection when
/// fewer are seen, cannot be a coincidence; anything less is worth a wider search. (On raw
/// images with anatomy the detections scatter by about a pixel, so a 1 px bound sent every
/// good match through the whole hypothesis list and the mirrored search: 100+ ms.)
bool convincing(const FiducialMatch& m, size_t detections) {
  if (m.rmsPx >= 1.5) return false;
  return m.size() >= 12 || (m.size() >= 6 && m.size() + 3 >= detections);
}

Candidates searchWithoutPrior(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                              const Layout& layout, const CArmCamera& cam, const FiducialMatchOptions& o);

Candidates matchFromPrior(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                          const Layout& layout, const CArmCamera& cam, const Mat4& prior,
                          const FiducialMatchOptions& o) {
  // A far prior: register its predicted pattern to the detections in 2D first (best
  // shift, then a few rounds of closest-point similarity fits with a shrinking gate),
  // so that 20 mm / 10 deg of prior error (160 px, tens of px of rotation) is absorbed
  // before any 3D fit; the pairs that then agree within half a diameter seed the pose.
  Prediction pred = predict(frame, cam, prior);
  const Vec2 off = bestOffset(dets, pred, 1.0);
  for (auto& uv : pred.uv) uv += off;
  FiducialMatchOptions gated = o;
  for (double gate : {1.0, 0.8, 0.6}) {
    gated.gateDiameters = gate;
    const Pairs p = toPairs(assign(dets, pred, Vec2::Zero(), gated));
    if (p.det.size() < 3) break;
    std::vector<Vec2> from, to;
    for (size_t n = 0; n < p.det.size(); ++n) {
      from.push_back(pred.uv[p.fid[n]]);
      to.push_back(dets[p.det[n]].uv);
    }
    const Mat3 S = fitSimilarity2D(from, to);
    for (auto& uv : pred.uv)
      if (std::isfinite(uv.x())) uv = (S * uv.homogeneous()).head<2>();
  }
  gated.gateDiameters = 0.5;
  const Pairs seed = toPairs(assign(dets, pred, Vec2::Zero(), gated));
  std::vector<Mat4> starts = initialPoses(dets, frame, cam, seed, &prior, layout.planeOf);
  starts.push_back(prior);
  Candidates c;
  refineAll(dets, frame, cam, starts, o, c);
  return c;
}

/// The refusals every match passes through (Docs/Pose.md "Matching"): too few pairs, all
/// of them in one plane, or (without a prior) a distinct labelling nearly as good. A
/// refused match keeps no pairs, only the reason, so nothing downstream can use it.
FiducialMatch vetted(Candidates c, const FrameDefinition& frame, const FiducialMatchOptions& o, bool checkAmbiguity) {
  FiducialMatch m = c.best;
  if (c.alternative.size()) {
    m.alternativePairs = c.alternative.size();
    m.alternativeRmsPx = c.alternative.rmsPx;
    m.alternativeFGToSource = c.alternative.FGToSource;
  }
  if (m.size() == 0 || m.mirrored) return m;
  auto refuse = [&](const std::string& why) {
    FiducialMatch r;
    r.refusal = why;
    r.alternativePairs = m.alternativePairs;
    r.alternativeRmsPx = m.alternativeRmsPx;
    r.alternativeFGToSource = m.alternativeFGToSource;
    return r;
  };
  const std::string n = std::to_string(m.size());
  if (static_cast<int>(m.size()) < o.minPairs)
    return refuse("only " + n + " consistent fiducials matched (at least " + std::to_string(o.minPairs) +
                  " needed: fewer fit some wrong labelling too)");
  std::vector<Vec3> X;
  for (int f : m.fiducial) X.push_back(frame.fiducials[f].center);
  if (o.refuseFlat && flatness(X) < o.flatThreshold)
    return refuse("the " + n +
                  " fiducials matched lie in one plane (flat set): the pose has two mirror-tilted "
                  "solutions and no DLT");
  if (checkAmbiguity && c.alternative.size() >= 4 && c.alternative.size() + size_t(o.ambiguityPairs) > m.size() &&
      c.alternative.rmsPx < std::max(1.5, 2 * m.rmsPx))
    return refuse("ambiguous: " + n + " fiducials matched, but another labelling explains " +
                  std::to_string(c.alternative.size()) + " of the blobs about as well");
  return m;
}

} // namespace

FiducialMatch matchFiducials(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                             const CArmCamera& cam, const Mat4& prior, const FiducialMatchOptions& o) {
  if (dets.empty() || frame.fiducials.empty()) return {};
  const Layout layout = layoutOf(frame);
  Candidates m = matchFromPrior(dets, frame, layout, cam, prior, o);
  if (convincing(m.best, dets.size())) return vetted(m, frame, o, false);
  // The prior led nowhere convincing: the prior-free search decides.
  Candidates free = searchWithoutPrior(dets, frame, layout, cam, o);
  if ((m.best.size() == 0 || better(free.best, m.best)) && free.best.size() >= 4) return vetted(free, frame, o, true);
  return vetted(m, frame, o, false);
}

namespace {

Candidates searchWithoutPrior(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                              const Layout& layout, const CArmCamera& cam, const FiducialMatchOptions& o) {
  Candidates cands;
  if (dets.size() < 4 || frame.fiducials.size() < 4 || layout.planes.empty()) return cands;
  // Hypotheses: detections (a, b) <-> spheres (p, q) of one plane define a 2D similarity
  // from the plane's coordinates to the image (weak perspective). Its scale s (px per mm)
  // must agree with the blobs' sizes (diameter ~ s * D), which prunes most pairs.
  struct Hypothesis {
    int inliers;
    double error;
    Mat3 A; // image = A * (x, y, 1), (x, y) in the plane
    int plane;
  };
  std::vector<Hypothesis> hyps;
  const auto& F = frame.fiducials;
  const auto& planeOf = layout.planeOf;
  const auto& X2 = layout.inPlane;
  // Inlier radius: a third of the closest spacing of two spheres of one plane (mm).
  double spacing = kInf;
  for (size_t p = 0; p < F.size(); ++p)
    for (size_t q = p + 1; q < F.size(); ++q)
      if (planeOf[p] >= 0 && planeOf[p] == planeOf[q]) spacing = std::min(spacing, (X2[p] - X2[q]).norm());
  const double tauMm = 0.35 * spacing;
  // Partners b among the 5 nearest detections of a: a plane's spheres have near
  // neighbours of their own plane, and this keeps the search at O(19 x 5) image pairs.
  std::vector<std::vector<size_t>> near(dets.size());
  for (size_t a = 0; a < dets.size(); ++a) {
    std::vector<size_t> idx;
    for (size_t b = 0; b < dets.size(); ++b)
      if (b != a) idx.push_back(b);
    const size_t k = std::min<size_t>(5, idx.size());
    std::partial_sort(idx.begin(), idx.begin() + k, idx.end(), [&](size_t x, size_t y) {
      return (dets[x].uv - dets[a].uv).squaredNorm() < (dets[y].uv - dets[a].uv).squaredNorm();
    });
    near[a].assign(idx.begin(), idx.begin() + k);
  }
  // The inlier counts below look up thousands of nearest detections: with the detections
  // sorted by u, only those within tau in u need a distance (and no square root but the
  // nearest's).
  std::vector<Vec2> byU;
  for (const auto& d : dets) byU.push_back(d.uv);
  std::sort(byU.begin(), byU.end(), [](const Vec2& x, const Vec2& y) { return x.x() < y.x(); });
  auto nearestWithin = [&](const Vec2& pr, double tau) { // distance to the nearest detection when < tau
    auto it = std::lower_bound(byU.begin(), byU.end(), pr.x() - tau, [](const Vec2& d, double u) { return d.x() < u; });
    double best2 = tau * tau;
    bool found = false;
    for (; it != byU.end() && it->x() <= pr.x() + tau; ++it) {
      const double d2 = (*it - pr).squaredNorm();
      if (d2 < best2) best2 = d2, found = true;
    }
    return found ? std::sqrt(best2) : kInf;
  };
  // Each detection's hypotheses on the available cores, gathered in detection order.
  std::vector<std::vector<Hypothesis>> perDet(dets.size());
  parallelFor(static_cast<long>(dets.size()), o.threads, [&](long a0, long a1) {
    for (size_t a = size_t(a0); a < size_t(a1); ++a)
      for (size_t b : near[a]) {
        // (b, a) onto (q, p) is the same map as (a, b) onto (p, q): score mutual neighbours once.
        if (b < a && std::find(near[b].begin(), near[b].end(), a) != near[b].end()) continue;
        const double da = dets[a].diameterPx, db = dets[b].diameterPx;
        if (std::abs(da - db) > 0.2 * std::max(da, db)) continue; // one plane: similar sizes
        const Vec2 du = dets[b].uv - dets[a].uv;
        for (size_t p = 0; p < F.size(); ++p)
          for (size_t q = 0; q < F.size(); ++q) {
            if (p == q || planeOf[p] < 0 || planeOf[p] != planeOf[q]) continue;
            const Vec2 dx = X2[q] - X2[p];
            const double s = du.norm() / dx.norm();
            const double sizeRatio = s * F[p].diameter / (0.5 * (da + db));
            if (sizeRatio < 0.75 || sizeRatio > 1.33) continue;
            // The similarity s R(theta) taking dx onto du, without trigonometry:
            // s cos = du . dx / |dx|^2, s sin = (dx x du) / |dx|^2.
            const double n2 = dx.squaredNorm(), sc = du.dot(dx) / n2, ss = (dx.x() * du.y() - dx.y() * du.x()) / n2;
            Eigen::Matrix2d M;
            M << sc, -ss, ss, sc;
            const Vec2 t = dets[a].uv - M * X2[p];
            int inliers = 0;
            double err = 0;
            const double tau = tauMm * s;
            for (int r : layout.planes[planeOf[p]].members) {
              const double nearest = nearestWithin(M * X2[r] + t, tau);
              if (nearest < tau) {
                ++inliers;
                err += nearest / s;
              }
            }
            Mat3 A = Mat3::Identity();
            A.topLeftCorner<2, 2>() = M;
            A.topRightCorner<2, 1>() = t;
            perDet[a].push_back({inliers, err, A, planeOf[p]});
          }
      }
  });
  for (const auto& h : perDet) hyps.insert(hyps.end(), h.begin(), h.end());
  // Only the best 30 with >= 4 inliers are ever tried (below): order just those.
  const size_t top = std::min<size_t>(hyps.size(), 31);
  std::partial_sort(hyps.begin(), hyps.begin() + top, hyps.end(), [](const Hypothesis& x, const Hypothesis& y) {
    return x.inliers != y.inliers ? x.inliers > y.inliers : x.error < y.error;
  });
  hyps.resize(top);
  // Pairs of one plane under an image map A (3x3 affine) within tau px, nearest first.
  auto planePairs = [&](const Mat3& A, int plane, double tau) {
    Pairs pairs;
    std::vector<char> usedDet(dets.size(), 0);
    for (int r : layout.planes[plane].members) {
      const Vec2 pr = (A * X2[r].homogeneous()).head<2>();
      int nearest = -1;
      double nd = kInf;
      for (size_t d = 0; d < dets.size(); ++d)
        if (!usedDet[d] && (dets[d].uv - pr).norm() < nd) {
          nd = (dets[d].uv - pr).norm();
          nearest = static_cast<int>(d);
        }
      if (nearest >= 0 && nd < tau) {
        usedDet[nearest] = 1;
        pairs.det.push_back(nearest);
        pairs.fid.push_back(r);
      }
    }
    return pairs;
  };
  int tried = 0;
  for (const auto& h : hyps) {
    if (h.inliers < 4) continue;
    if (++tried > 30) break;
    // The similarity ignores foreshortening (cos 20 deg = 0.94); an affine map fitted to
    // its inliers does not, so re-gather the plane's pairs with it at a tighter radius.
    const double scale = h.A.topLeftCorner<2, 2>().col(0).norm();
    Mat3 A = h.A;
    Pairs pairs = planePairs(A, h.plane, tauMm * scale);
    for (int round = 0; round < 2 && pairs.det.size() >= 3; ++round) {
      Eigen::MatrixXd M(pairs.det.size(), 3);
      Eigen::MatrixXd Y(pairs.det.size(), 2);
      for (size_t n = 0; n < pairs.det.size(); ++n) {
        M.row(n) << X2[pairs.fid[n]].x(), X2[pairs.fid[n]].y(), 1;
        Y.row(n) = dets[pairs.det[n]].uv.transpose();
      }
      const Eigen::MatrixXd X = M.colPivHouseholderQr().solve(Y); // 3 x 2
      A.topRows<2>() = X.transpose();
      pairs = planePairs(A, h.plane, 0.6 * tauMm * scale);
    }
    // Once the answer is convincing, only a hypothesis that contradicts it is worth a
    // refinement: it may be the runner-up that shows the answer ambiguous (a symmetric
    // layout), whereas one that agrees would only find the same labelling again. And only
    // one whose starting pose already explains nearly as many blobs could become a
    // runner-up within o.ambiguityPairs (unless every alternative is wanted).
    const bool runnerUpSearch = convincing(cands.best, dets.size());
    if (runnerUpSearch) {
      FiducialMatch seed;
      seed.detection = pairs.det;
      seed.fiducial = pairs.fid;
      if (seed.size() < 4 || !distinct(seed, cands.best)) continue;
    }
    std::vector<Mat4> starts = initialPoses(dets, frame, cam, pairs, nullptr, planeOf);
    if (runnerUpSearch && !o.exploreAlternatives) {
      const int need = int(cands.best.size()) - o.ambiguityPairs - 3;
      starts.erase(std::remove_if(starts.begin(), starts.end(),
                                  [&](const Mat4& T) { return explainedBlobs(dets, frame, cam, T) < need; }),
                   starts.end());
    }
    refineAll(dets, frame, cam, starts, o, cands);
  }
  return cands;
}

/// Prior-free search plus the mirrored check, before the refusals.
Candidates withoutPrior(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame, const Layout& layout,
                        const CArmCamera& cam, const FiducialMatchOptions& o) {
  Candidates m = searchWithoutPrior(dets, frame, layout, cam, o);
  if (convincing(m.best, dets.size()) || !o.searchMirrored) return m;
  // A poor match may mean the image is stored mirrored: if the detections flipped in u are
  // explained far better, say so instead of returning either answer.
  std::vector<FiducialDetection> flipped = dets;
  for (auto& d : flipped) d.uv.x() = cam.width() - 1 - d.uv.x();
  const FiducialMatch f = searchWithoutPrior(flipped, frame, layout, cam, o).best;
  if (f.size() >= 6 && f.rmsPx < 1.0 && f.size() >= m.best.size() + 3) {
    Candidates mirrored;
    mirrored.best.mirrored = true;
    return mirrored;
  }
  // Explained about as well either way: a mirror-symmetric layout, whose labels cannot
  // be trusted; the flipped answer is the runner-up.
  if (f.size() >= 4 && (m.alternative.size() == 0 || better(f, m.alternative))) { m.alternative = f; }
  return m;
}

} // namespace

FiducialMatch matchFiducialsWithoutPrior(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                                         const CArmCamera& cam, const FiducialMatchOptions& o) {
  const Layout layout = layoutOf(frame);
  return vetted(withoutPrior(dets, frame, layout, cam, o), frame, o, true);
}

} // namespace mtfn
