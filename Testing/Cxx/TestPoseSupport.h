#pragma once
// Synthetic C-arm views of the mounting frame for the pose tests.
#include "Case/CaseData.h"
#include "Detection/FiducialDetector.h"
#include "Geometry/CArmCamera.h"
#include "Geometry/CArmPose.h"
#include "IO/CaseIO.h"

#include <random>

namespace mtfn::test {

inline FrameDefinition bundledFrame() { return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json"); }

inline CArmCamera paperCamera() { return CArmCamera(1017, 1017, 1000.0, Vec2(0.29, 0.29)); }

/// T_FG^Source of a view within +-maxDeg of AP (both angles), the FG origin 430 mm from
/// the source, offset by up to +-maxShift mm.
inline Mat4 randomView(std::mt19937_64& rng, double maxDeg = 20, double maxShift = 30) {
  std::uniform_real_distribution<double> A(-maxDeg, maxDeg), S(-maxShift, maxShift);
  const double deg = M_PI / 180;
  const Vec3 iso(S(rng), S(rng), S(rng));
  const Mat4 sourceToTable = sourceToLPSFromAngles(A(rng) * deg, A(rng) * deg, 600, iso);
  const Mat4 fgToTable = fgToLPSNominal(Vec3(0, 170, 0));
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

/// Exact projections with noise sigma (px) and 3% size noise, `drop` fiducials removed,
/// `spurious` random blobs added, shuffled.
inline SyntheticDetections syntheticDetections(std::mt19937_64& rng, const FrameDefinition& frame, const CArmCamera& cam,
                                               const Mat4& T, double sigma, int drop, int spurious) {
  std::normal_distribution<double> N;
  SyntheticDetections s;
  std::vector<int> order(frame.fiducials.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  const double f = cam.focalLengthPx().x();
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
    d.uv = Vec2(U(rng), U(rng));
    d.diameterPx = dsum / (order.size() - drop) * (0.8 + 0.4 * std::uniform_real_distribution<double>()(rng));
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
