#pragma once
// Simulated fluoroscopy for the decomposition tests: the small digital torso behind the
// bundled frame, rendered with the frame's artefacts apart so the clean image is known.
#include "Phantom/PhantomGenerator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "TestPoseSupport.h"

#include <opencv2/core.hpp>

#include <cmath>

namespace mtfn::test {

inline const VolumeF& decompositionTorso(TorsoPhantomInfo* info = nullptr) {
  static TorsoPhantomInfo torsoInfo;
  static const VolumeF v = [] {
    PhantomGrid g;
    g.size = {92, 70, 100};
    g.spacing = Vec3(3.2, 3.2, 4);
    g.supersampling = 2;
    return generateTorsoPhantom(g, &torsoInfo);
  }();
  if (info) *info = torsoInfo;
  return v;
}

struct DecompositionView {
  CArmCamera cam;
  CasePoses poses;
  SimulatedFluoro sim; ///< lineIntegral (input), clean (truth), artifacts
};

inline DecompositionView simulateDecompositionView(const CaseScenario& s, double photons = 2000, bool noise = true) {
  DecompositionView v;
  v.cam = paperCamera();
  const VolumeF& ct = decompositionTorso();
  v.poses = makeCasePoses(s, ct.center());
  SimulationOptions o;
  o.artifactsApart = true;
  o.photons = photons;
  o.noise = noise;
  o.seed = s.seed;
  v.sim = simulateFluoro(ct, bundledFrame(), v.cam, v.poses.patientToSource, v.poses.FGToSource, o);
  return v;
}

/// PSNR (dB) of an image against the truth, the peak being the truth's range.
inline double psnrDb(const cv::Mat& image, const cv::Mat& truth, const cv::Mat& mask = cv::Mat()) {
  double lo, hi;
  cv::minMaxLoc(truth, &lo, &hi);
  cv::Mat d = image - truth;
  d = d.mul(d);
  const double mse = mask.empty() ? cv::mean(d)[0] : cv::mean(d, mask)[0];
  return 10 * std::log10((hi - lo) * (hi - lo) / mse);
}

} // namespace mtfn::test
