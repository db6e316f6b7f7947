#pragma once
// The small simulated torso the registration stage tests share: a 3.2 mm CT, AP at SOD 600,
// the fixed image the simulator's Siddon projection with Poisson noise at N0 = 2000 (no
// frame, no focal spot). Small detector (256^2 px of 1.16 mm: a registration in a fraction
// of a second) or the paper's (1017^2 px of 0.29 mm: the image size of a real case).
#include "DRR/LevelVolumes.h"
#include "Geometry/CArmPose.h"
#include "Phantom/PhantomGenerator.h"
#include "Registration/Metrics.h"
#include "Registration/PoseParameterization.h"
#include "Simulation/FluoroSimulator.h"

#include <vector>

namespace mtfn::test {

struct SmallTorso {
  VolumeF ct = generateTorsoPhantom([] {
    PhantomGrid g;
    g.size = {92, 70, 100};
    g.spacing = Vec3(3.2, 3.2, 4);
    return g;
  }());
  CArmCamera cam;
  Mat4 G = invertRigid(sourceToLPSFromAngles(0, 0, 600, ct.center())); ///< the true T_Patient^Source
  LevelVolumes vols;
  std::vector<Vec3> targets; ///< a box 80 x 120 mm about the CT centre, and the centre

  explicit SmallTorso(bool paperDetector = false)
      : cam(paperDetector ? CArmCamera(1017, 1017, 1000, Vec2(0.29, 0.29))
                          : CArmCamera(256, 256, 1000, Vec2(1.16, 1.16))),
        vols(ct, cam, 600, {8, 4}) {
    for (int dx : {-40, 40})
      for (int dz : {-60, 60}) targets.push_back(ct.center() + Vec3(dx, 0, dz));
    targets.push_back(ct.center());
  }
  cv::Mat fixed(std::uint64_t seed) const {
    SimulationOptions so;
    so.includeFrame = false;
    so.focalSpot = 0;
    so.seed = seed;
    return simulateFluoro(ct, FrameDefinition{}, cam, G, Mat4::Identity(), so).lineIntegral;
  }
  /// G moved by delta (rad x3, mm x3) in the Source-aligned frame about the CT centre, rotation vector.
  Mat4 moved(const Vec6& delta) const {
    return PoseParameterization(G, ct.center(), PoseParameterKind::RotationVector).patientToSource(delta);
  }
  double mpd(const Mat4& pose) const { return meanProjectionDistance(targets, G, pose, cam); }
};

} // namespace mtfn::test
