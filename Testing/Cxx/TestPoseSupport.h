#pragma once
// Synthetic C-arm views of the mounting frame for the pose tests.
#include "Case/CaseData.h"
#include "Detection/FiducialDetector.h"
#include "Geometry/CArmCamera.h"
#include "Geometry/CArmPose.h"
#include "IO/CaseIO.h"

#include <random>

namespace mtfn::test {

inline FrameDefinition bundledFrame() {
  return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json");
}

inline CArmCamera paperCamera() { return CArmCamera(1017, 1017, 1000.0, Vec2(0.29, 0.29)); }

/// T_FG^Source of a view within +-maxDeg of AP (both angles) about an isocentre within
/// +-maxShift mm of the frame's centre, 600 mm from the source (the phantom near the
/// isocentre, Docs/Algorithms.md oracle 3.a).
inline Mat4 randomView(std::mt19937_64& rng, double maxDeg = 20, double maxShift = 30) {
  std::uniform_real_distribution<double> A(-maxDeg, maxDeg), S(-maxShift, maxShift);
  const double deg = M_PI / 180;
  const Mat4 fgToTable = fgToLPSNominal(Vec3::Zero());
  const Vec3 iso = transformPoint(fgToTable, Vec3(0, 0, 20)) + Vec3(S(rng), S(rng), S(rng));
  const Mat4 sourceToTable = sourceToLPSFromAngles(A(rng) * deg, A(rng) * deg, 600, iso);
  return invertRigid(sourceToTable) * fgToTable;
}

/// A rigid perturbation of exactly `deg` degrees and `mm` millimetres (random directions).
inline Mat4 perturbation(std::mt19937_64& rng, double deg, double mm) {
  std::normal_distribution<double> N;
  const Vec3 axis = Vec3(N(rng), N(rng), N(rng)).normalized(), dir = Vec3(N(rng), N(rng), N(rng)).normalized();
  return makeRigid(Eigen::AngleAxisd(deg * M_PI / 180, axis).toRotationMatrix(), mm * dir);
}

struct SyntheticDetections {
  std::vector<FiducialDetection> detections;
  std::vector<int> truthId; ///< fiducial id per detection, -1 for spurious
};

/// What a detector reports of the frame: the fiducials inside the image (a blob radius
/// from its edges), minus overlapping pairs (the detector drops merged blobs), with noise
/// sigma (px) and 3% size noise; `drop` of them removed, `spurious` blobs added away from
/// every fiducial's projection (one at a missing sphere's place would be that sphere),
/// shuffled.
inline SyntheticDetections syntheticDetections(std::mt19937_64& rng, const FrameDefinition& frame,
                                               const CArmCamera& cam, const Mat4& T, double sigma, int drop,
                                               int spurious) {
  std::normal_distribution<double> N;
  SyntheticDetections s;
  const double f = cam.focalLengthPx().x();
  std::vector<int> order;
  for (size_t i = 0; i < frame.fiducials.size(); ++i) {
    const Vec3 x = transformPoint(T, frame.fiducials[i].center);
    const Vec2 uv = cam.project(x);
    const double r = frame.fiducials[i].diameter * f / x.z() / 2;
    if (uv.x() >= r && uv.y() >= r && uv.x() <= cam.width() - 1 - r && uv.y() <= cam.height() - 1 - r)
      order.push_back(static_cast<int>(i));
  }
  auto projected = [&](int i) { return cam.project(T, frame.fiducials[i].center); };
  auto diameter = [&](int i) {
    return frame.fiducials[i].diameter * f / transformPoint(T, frame.fiducials[i].center).z();
  };
  std::vector<int> separate;
  for (int i : order) {
    bool overlaps = false;
    for (int j : order)
      if (j != i && (projected(i) - projected(j)).norm() < 0.5 * (diameter(i) + diameter(j))) overlaps = true;
    if (!overlaps) separate.push_back(i);
  }
  order = separate;
  drop = std::min<int>(drop, static_cast<int>(order.size()));
  std::shuffle(order.begin(), order.end(), rng);
  double dsum = 0;
  for (size_t n = drop; n < order.size(); ++n) {
    const Fiducial& fid = frame.fiducials[order[n]];
    const Vec3 x = transformPoint(T, fid.center);
    FiducialDetection d;
    d.uv = cam.project(x) + sigma * Vec2(N(rng), N(rng));
    d.diameterPx = fid.diameter * f / x.z() * (1 + 0.03 * N(rng));
    dsum += d.diameterPx;
    s.detections.push_back(d);
    s.truthId.push_back(fid.id);
  }
  std::uniform_real_distribution<double> U(0.1 * cam.width(), 0.9 * cam.width());
  for (int k = 0; k < spurious; ++k) {
    FiducialDetection d;
    bool clear;
    do {
      d.uv = Vec2(U(rng), U(rng));
      clear = true;
      for (size_t i = 0; i < frame.fiducials.size(); ++i)
        if ((d.uv - projected(static_cast<int>(i))).norm() < 2 * diameter(static_cast<int>(i))) clear = false;
    } while (!clear);
    const double mean = order.size() > size_t(drop) ? dsum / (order.size() - drop) : 30.0;
    d.diameterPx = mean * (0.8 + 0.4 * std::uniform_real_distribution<double>()(rng));
    s.detections.push_back(d);
    s.truthId.push_back(-1);
  }
  std::vector<size_t> perm(s.detections.size());
  for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  SyntheticDetections out;
  for (size_t i : perm) {
    out.detections.push_back(s.detections[i]);
    out.truthId.push_back(s.truthId[i]);
  }
  return out;
}

} // namespace mtfn::test
