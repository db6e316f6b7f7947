#pragma once
// Shared by the calibration tests: the project's frame and pyramid definitions, moved by
// a known rigid motion before the phantom generator paints them, so the CT shows the
// physical objects in a known pose.
#include "Case/CaseData.h"
#include "IO/CaseIO.h"
#include "IO/PlusSequence.h"
#include "Phantom/PhantomGenerator.h"

#include <cmath>
#include <random>
#include <string>

namespace mtfn::test {

inline FrameDefinition projectFrame() {
  return readFrame(std::string(MTFN_SOURCE_DIR) + "/Resources/Frames/MountingFrame19.frame.json");
}
inline PyramidDefinition projectPyramid() {
  return readPyramid(std::string(MTFN_SOURCE_DIR) + "/Resources/Phantoms/Pyramid13.pyramid.json");
}

/// Sphere centres (and the centres of the plates) moved by T. The generator's plates are
/// axis-aligned boxes, so only their centres follow T: what matters here is the spheres.
inline FrameDefinition moved(FrameDefinition f, const Mat4& T) {
  for (auto& x : f.fiducials) x.center = transformPoint(T, x.center);
  for (auto& p : f.plates) p.center = transformPoint(T, p.center);
  return f;
}
inline PyramidDefinition moved(PyramidDefinition p, const Mat4& T) {
  for (auto& s : p.spheres) s.center = transformPoint(T, s.center);
  for (auto& s : p.steps) s.center = transformPoint(T, s.center);
  return p;
}

/// A grid of `spacing` mm covering `extentMm` (cube side) with the given direction.
inline PhantomGrid cubeGrid(double spacing, double extentMm, const Mat3& direction = Mat3::Identity(),
                            double heightMm = 0) {
  PhantomGrid g;
  const int n = static_cast<int>(std::ceil(extentMm / spacing));
  const int nz = static_cast<int>(std::ceil((heightMm > 0 ? heightMm : extentMm) / spacing));
  g.size = {n, n, nz};
  g.spacing = Vec3::Constant(spacing);
  g.direction = direction;
  g.supersampling = 4;
  return g;
}

/// A tracked stylus recording (Plus layout, transform "StylusToTracker") that rests the
/// tip on each of `tipsMT` in turn for `dwellS` seconds, wobbling the stylus about its tip
/// by a few degrees, and moves between them in `moveS` seconds; `leadIn` adds a pause of
/// 3 s at `leadInPoint` first (a stylus lying on the table). Tip noise `sigma` mm per axis,
/// 20 Hz, every 17th frame INVALID.
inline PlusSequence dwellRecording(const std::vector<Vec3>& tipsMT, const Vec3& tipInStylus, double sigma,
                                   unsigned seed, bool leadIn = false, const Vec3& leadInPoint = Vec3(300, 0, -100),
                                   double dwellS = 2.0, double moveS = 1.5) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  const double dt = 0.05;
  PlusSequence seq;
  PlusTransformTrack track;
  std::vector<Vec3> stops = tipsMT;
  std::vector<double> stopTime(stops.size(), dwellS);
  if (leadIn) {
    stops.insert(stops.begin(), leadInPoint);
    stopTime.insert(stopTime.begin(), 3.0);
  }
  const Mat3 base = rotationFromEulerXYZ(Vec3(2.6, 0.2, -0.4)); // stylus pointing down into the phantom
  double t = 10.0;
  auto emit = [&](const Vec3& tip, const Mat3& R) {
    const int f = static_cast<int>(seq.timestamps.size());
    const Vec3 n(noise(rng), noise(rng), noise(rng));
    seq.timestamps.push_back(t);
    if (f % 17 == 16) {
      track.matrices.push_back(Mat4::Zero());
      track.status.push_back("INVALID");
    } else {
      track.matrices.push_back(makeRigid(R, tip + n - R * tipInStylus));
      track.status.push_back("OK");
    }
    t += dt;
  };
  for (size_t s = 0; s < stops.size(); ++s) {
    const int nd = static_cast<int>(std::round(stopTime[s] / dt));
    for (int k = 0; k < nd; ++k) {
      const double a = 2 * M_PI * k / nd;
      emit(stops[s], base * rotationFromVector(Vec3(0.06 * std::sin(a), 0.05 * std::cos(2 * a), 0.1 * std::sin(a))));
    }
    if (s + 1 == stops.size()) break;
    const int nm = static_cast<int>(std::round(moveS / dt));
    for (int k = 1; k <= nm; ++k) {
      const double u = static_cast<double>(k) / (nm + 1);
      // Lift 30 mm between spheres, as a hand would.
      emit((1 - u) * stops[s] + u * stops[s + 1] + Vec3(0, 0, 30 * std::sin(M_PI * u)), base);
    }
  }
  seq.frameCount = static_cast<int>(seq.timestamps.size());
  seq.transforms["StylusToTracker"] = track;
  return seq;
}

} // namespace mtfn::test
