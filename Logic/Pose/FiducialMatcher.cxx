#include "Pose/FiducialMatcher.h"

#include "Core/Error.h"
#include "Pose/Hungarian.h"
#include "Pose/PnP.h"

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
  return solveAssignment(C);
}

/// The 2D shift that brings the most predictions within half an expected diameter of a
/// detection (candidates: every detection-prediction difference).
Vec2 bestOffset(const std::vector<FiducialDetection>& dets, const Prediction& pred) {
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
        if (nearest < 0.5 * pred.diameter[k]) {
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

bool fitPose(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame, const CArmCamera& cam,
             const Pairs& pairs, PnPResult& out) {
  if (pairs.det.size() < 4) return false;
  std::vector<Vec2> uv;
  std::vector<Vec3> X;
  for (size_t n = 0; n < pairs.det.size(); ++n) {
    uv.push_back(dets[pairs.det[n]].uv);
    X.push_back(frame.fiducials[pairs.fid[n]].center);
  }
  try {
    out = solvePnP(uv, X, cam);
  } catch (const ProcessingError&) {
    return false;
  }
  return true;
}

/// Predict-and-assign iterations from a pose; then drop pairs that reproject badly.
FiducialMatch refineFrom(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                         const CArmCamera& cam, Mat4 T, bool findOffset, const FiducialMatchOptions& o) {
  FiducialMatch result;
  std::vector<int> previous;
  PnPResult pose;
  bool have = false;
  for (int it = 0; it < o.maxIterations; ++it) {
    const Prediction pred = predict(frame, cam, T);
    const Vec2 off = (findOffset && it == 0) ? bestOffset(dets, pred) : Vec2::Zero();
    const std::vector<int> a = assign(dets, pred, off, o);
    if (have && a == previous) break;
    previous = a;
    PnPResult p;
    if (!fitPose(dets, frame, cam, toPairs(a), p)) break;
    pose = p;
    have = true;
    T = p.XToSource;
  }
  if (!have) return result;
  // Outliers: pairs reprojecting far worse than the rest.
  Pairs pairs = toPairs(previous);
  for (int round = 0; round < 2; ++round) {
    const double gate = std::max(o.outlierPx, 4 * pose.rmsPx);
    Pairs kept;
    for (size_t n = 0; n < pairs.det.size(); ++n) {
      const Vec2 uv = cam.project(pose.XToSource, frame.fiducials[pairs.fid[n]].center);
      if ((uv - dets[pairs.det[n]].uv).norm() <= gate) {
        kept.det.push_back(pairs.det[n]);
        kept.fid.push_back(pairs.fid[n]);
      }
    }
    if (kept.det.size() == pairs.det.size()) break;
    PnPResult p;
    if (!fitPose(dets, frame, cam, kept, p)) return result;
    pairs = kept;
    pose = p;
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

} // namespace

FiducialMatch matchFiducials(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                             const CArmCamera& cam, const Mat4& prior, const FiducialMatchOptions& o) {
  if (dets.empty() || frame.fiducials.empty()) return {};
  return refineFrom(dets, frame, cam, prior, true, o);
}

FiducialMatch matchFiducialsWithoutPrior(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                                         const CArmCamera& cam, const FiducialMatchOptions& o) {
  if (dets.size() < 4 || frame.fiducials.size() < 4) return {};
  // Hypotheses: detections (a, b) <-> spheres (p, q) of one layer define a 2D similarity
  // from the layer's (x, y) to the image (weak perspective). Its scale s (px per mm) must
  // agree with the blobs' sizes (diameter ~ s * D), which prunes most pairs.
  struct Hypothesis {
    int inliers;
    double error;
    Mat3 A; // image = A * (x, y, 1)
    Fiducial::Layer layer;
    bool mirrored;
  };
  std::vector<Hypothesis> hyps;
  const auto& F = frame.fiducials;
  // Inlier radius: a third of the closest spacing of two spheres of one layer (mm).
  double spacing = kInf;
  for (size_t p = 0; p < F.size(); ++p)
    for (size_t q = p + 1; q < F.size(); ++q)
      if (F[p].layer == F[q].layer) spacing = std::min(spacing, (F[p].center - F[q].center).head<2>().norm());
  const double tauMm = 0.35 * spacing;
  for (size_t a = 0; a < dets.size(); ++a)
    for (size_t b = 0; b < dets.size(); ++b) {
      if (a == b) continue;
      const double da = dets[a].diameterPx, db = dets[b].diameterPx;
      if (std::abs(da - db) > 0.2 * std::max(da, db)) continue; // one layer: similar sizes
      const Vec2 du = dets[b].uv - dets[a].uv;
      for (size_t p = 0; p < F.size(); ++p)
        for (size_t q = 0; q < F.size(); ++q) {
          if (p == q || F[p].layer != F[q].layer) continue;
          const Vec2 dx = (F[q].center - F[p].center).head<2>();
          const double s = du.norm() / dx.norm();
          const double sizeRatio = s * F[p].diameter / (0.5 * (da + db));
          if (sizeRatio < 0.75 || sizeRatio > 1.33) continue;
          for (int mirror = 0; mirror < (o.searchMirrored ? 2 : 1); ++mirror) {
            const double sign = mirror ? -1.0 : 1.0;
            const Vec2 dxm(dx.x(), sign * dx.y());
            const double th = std::atan2(du.y(), du.x()) - std::atan2(dxm.y(), dxm.x());
            Eigen::Matrix2d M;
            M << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
            M = s * M * Vec2(1, sign).asDiagonal();
            const Vec2 t = dets[a].uv - M * F[p].center.head<2>();
            int inliers = 0;
            double err = 0;
            const double tau = tauMm * s;
            for (size_t r = 0; r < F.size(); ++r) {
              if (F[r].layer != F[p].layer) continue;
              const Vec2 pr = M * F[r].center.head<2>() + t;
              double nearest = kInf;
              for (const auto& d : dets) nearest = std::min(nearest, (d.uv - pr).norm());
              if (nearest < tau) {
                ++inliers;
                err += nearest / s;
              }
            }
            Mat3 A = Mat3::Identity();
            A.topLeftCorner<2, 2>() = M;
            A.topRightCorner<2, 1>() = t;
            hyps.push_back({inliers, err, A, F[p].layer, mirror == 1});
          }
        }
    }
  std::sort(hyps.begin(), hyps.end(), [](const Hypothesis& x, const Hypothesis& y) {
    return x.inliers != y.inliers ? x.inliers > y.inliers : x.error < y.error;
  });
  // The best mirrored hypothesis explaining clearly more spheres than any proper one means
  // the image is stored mirrored: report it rather than fit a left-handed pose.
  int bestProper = 0, bestMirrored = 0;
  for (const auto& h : hyps) {
    int& best = h.mirrored ? bestMirrored : bestProper;
    best = std::max(best, h.inliers);
  }
  if (bestMirrored >= 4 && bestMirrored >= bestProper + 2) {
    FiducialMatch m;
    m.mirrored = true;
    return m;
  }
  FiducialMatch best;
  int tried = 0;
  for (const auto& h : hyps) {
    if (h.mirrored || h.inliers < 4) continue;
    if (++tried > 8) break;
    // Pairs of this layer from the hypothesis, then a planar PnP (SQPnP handles it).
    Pairs pairs;
    std::vector<char> usedDet(dets.size(), 0);
    for (size_t r = 0; r < F.size(); ++r) {
      if (F[r].layer != h.layer) continue;
      const Vec2 pr = (h.A * Vec3(F[r].center.x(), F[r].center.y(), 1)).head<2>();
      int nearest = -1;
      double nd = kInf;
      for (size_t d = 0; d < dets.size(); ++d)
        if (!usedDet[d] && (dets[d].uv - pr).norm() < nd) {
          nd = (dets[d].uv - pr).norm();
          nearest = static_cast<int>(d);
        }
      if (nearest >= 0 && nd < tauMm * h.A.topLeftCorner<2, 2>().col(0).norm()) {
        usedDet[nearest] = 1;
        pairs.det.push_back(nearest);
        pairs.fid.push_back(static_cast<int>(r));
      }
    }
    PnPResult pose;
    if (!fitPose(dets, frame, cam, pairs, pose)) continue;
    const FiducialMatch m = refineFrom(dets, frame, cam, pose.XToSource, false, o);
    if (m.size() >= 4 && (best.size() == 0 || better(m, best))) best = m;
    if (best.size() == dets.size() && best.rmsPx < 1.0) break; // everything explained
  }
  return best;
}

} // namespace mtfn
