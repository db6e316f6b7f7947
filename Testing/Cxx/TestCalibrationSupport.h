#pragma once
// Shared by the calibration tests: the project's frame and pyramid definitions, moved by
// a known rigid motion before the phantom generator paints them, so the CT shows the
// physical objects in a known pose.
#include "Case/CaseData.h"
#include "IO/CaseIO.h"
#include "Phantom/PhantomGenerator.h"

#include <string>

namespace mtfn::test {

inline FrameDefinition projectFrame() { return readFrame(std::string(MTFN_SOURCE_DIR) + "/Resources/Frames/MountingFrame19.frame.json"); }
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

} // namespace mtfn::test
