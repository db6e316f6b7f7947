#include "Pose/MatchReport.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mtfn {

const char* rejectionName(FiducialMatchReport::Rejection r) {
  switch (r) {
    case FiducialMatchReport::Rejection::Gate: return "gate";
    case FiducialMatchReport::Rejection::Size: return "size";
    case FiducialMatchReport::Rejection::Reprojection: return "reprojection";
    case FiducialMatchReport::Rejection::Taken: return "taken";
    case FiducialMatchReport::Rejection::NoPose: return "no pose";
  }
  return "?";
}

int FiducialMatchReport::count(Rejection r) const {
  return int(std::count_if(rejected.begin(), rejected.end(), [&](const RejectedBlob& b) { return b.why == r; }));
}

std::string FiducialMatchReport::summary() const {
  std::ostringstream s;
  if (expectedInView >= 0)
    s << expectedInView << " in view" << (overlapping ? " (+" + std::to_string(overlapping) + " overlapping)" : "")
      << ", ";
  s << detected << " detected, " << matched << " matched";
  if (!rejected.empty()) {
    s << "; rejected:";
    bool first = true;
    for (Rejection r :
         {Rejection::Gate, Rejection::Size, Rejection::Reprojection, Rejection::Taken, Rejection::NoPose}) {
      const int n = count(r);
      if (!n) continue;
      s << (first ? " " : ", ") << n << " " << rejectionName(r);
      first = false;
    }
  }
  if (!missedIds.empty()) {
    s << "; missed ids";
    for (int id : missedIds) s << " " << id;
  }
  if (mirrored) s << "; the image looks mirrored";
  if (!refusal.empty()) s << "; refused: " << refusal;
  return s.str();
}

FiducialMatchReport reportMatch(const std::vector<FiducialDetection>& dets, const FrameDefinition& frame,
                                const CArmCamera& cam, const FiducialMatch& m, const FiducialMatchOptions& o) {
  FiducialMatchReport r;
  r.detected = int(dets.size());
  r.matched = int(m.size());
  r.refusal = m.refusal;
  r.mirrored = m.mirrored;
  std::vector<char> isMatched(dets.size(), 0);
  for (int d : m.detection) isMatched[d] = 1;
  if (m.size() == 0) {
    for (size_t i = 0; i < dets.size(); ++i) r.rejected.push_back({int(i), FiducialMatchReport::Rejection::NoPose});
    return r;
  }
  const auto& F = frame.fiducials;
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  std::vector<Vec2> uv(F.size());
  std::vector<double> diameter(F.size(), 0);
  std::vector<char> front(F.size(), 0), taken(F.size(), 0);
  for (int k : m.fiducial) taken[k] = 1;
  r.expectedInView = 0;
  for (size_t k = 0; k < F.size(); ++k) {
    const Vec3 x = transformPoint(m.FGToSource, F[k].center);
    if (x.z() <= F[k].diameter) continue;
    front[k] = 1;
    uv[k] = cam.project(x);
    diameter[k] = F[k].diameter * f / x.z();
    const double rad = 0.5 * diameter[k];
    const bool inside = uv[k].x() >= rad && uv[k].y() >= rad && uv[k].x() <= cam.width() - 1 - rad &&
                        uv[k].y() <= cam.height() - 1 - rad;
    if (inside) front[k] = 2;
  }
  for (size_t k = 0; k < F.size(); ++k) {
    if (front[k] != 2) continue;
    bool overlaps = false; // merged blobs are dropped by the detector: not expected
    for (size_t j = 0; j < F.size(); ++j)
      if (j != k && front[j] && (uv[j] - uv[k]).norm() < 0.5 * (diameter[j] + diameter[k])) overlaps = true;
    if (overlaps) {
      ++r.overlapping;
      continue;
    }
    ++r.expectedInView;
    if (!taken[k]) r.missedIds.push_back(F[k].id);
  }
  for (size_t i = 0; i < dets.size(); ++i) {
    if (isMatched[i]) continue;
    FiducialMatchReport::RejectedBlob b;
    b.detection = int(i);
    double best = 1e300;
    int nearest = -1;
    for (size_t k = 0; k < F.size(); ++k)
      if (front[k] && (dets[i].uv - uv[k]).norm() < best) {
        best = (dets[i].uv - uv[k]).norm();
        nearest = int(k);
      }
    if (nearest < 0) {
      b.why = FiducialMatchReport::Rejection::Gate;
    } else {
      b.nearestId = F[nearest].id;
      b.distancePx = best;
      b.sizeRatio = dets[i].diameterPx / diameter[nearest];
      // The same order of tests as the matcher's final assignment: position, size, then
      // whether another blob took the sphere.
      using R = FiducialMatchReport::Rejection;
      if (best > 0.25 * diameter[nearest]) b.why = R::Gate;
      else if (std::abs(b.sizeRatio - 1) > o.maxSizeError) b.why = R::Size;
      else if (taken[nearest]) b.why = R::Taken;
      else b.why = R::Reprojection;
    }
    r.rejected.push_back(b);
  }
  return r;
}

} // namespace mtfn
