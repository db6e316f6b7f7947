// The classical decomposition on simulated fluoroscopy whose clean image is known (the
// simulator renders the frame's fiducials and coil traces apart): every fiducial in view
// found, none invented, the artifact-free image closer to the truth than the input, and
// the detector on the residual finding the same spheres.
#include "Decomposition/FluoroDecomposition.h"
#include "TestDecompositionSupport.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

using namespace mtfn;

namespace {

struct Truth {
  std::vector<Vec2> all;     ///< every fiducial's projection
  std::vector<Vec2> visible; ///< those wholly inside the image and overlapping no other
  double diameter = 0;       ///< the smallest apparent diameter (px)
};

Truth truthOf(const test::DecompositionView& v) {
  Truth t;
  const FrameDefinition frame = test::bundledFrame();
  std::vector<double> d;
  for (const Fiducial& f : frame.fiducials) {
    const Vec3 p = transformPoint(v.poses.FGToSource, f.center);
    t.all.push_back(v.cam.project(p));
    d.push_back(f.diameter * v.cam.focalLengthPx().x() / p.z());
  }
  t.diameter = *std::min_element(d.begin(), d.end());
  for (size_t i = 0; i < t.all.size(); ++i) {
    const Vec2& p = t.all[i];
    const double r = 0.5 * d[i] + 2;
    bool ok = p.x() >= r && p.y() >= r && p.x() <= v.cam.width() - 1 - r && p.y() <= v.cam.height() - 1 - r;
    for (size_t j = 0; j < t.all.size(); ++j)
      if (j != i && (t.all[j] - p).norm() < 0.5 * (d[i] + d[j]) + 2) ok = false;
    if (ok) t.visible.push_back(p);
  }
  return t;
}

double nearest(const Vec2& p, const std::vector<Vec2>& set) {
  double best = 1e300;
  for (const Vec2& q : set) best = std::min(best, (p - q).norm());
  return best;
}

struct Scenario {
  double primary, secondary;
};

} // namespace

TEST(DecompositionSimulated, FiducialsFoundAndTheImageCloserToTheTruth) {
  const FrameDefinition frame = test::bundledFrame();
  for (const Scenario sc : {Scenario{0, 0}, Scenario{10, 1}, Scenario{-15, -10}}) {
    CaseScenario s;
    s.primaryDeg = sc.primary;
    s.secondaryDeg = sc.secondary;
    const test::DecompositionView v = test::simulateDecompositionView(s);
    const Truth truth = truthOf(v);
    const DecompositionOptions o = decompositionOptionsFor(v.cam, frame);
    const FluoroDecomposition d = decomposeFluoro(v.sim.lineIntegral, o);
    const std::string view = "view " + std::to_string(sc.primary) + "/" + std::to_string(sc.secondary);

    // Recall: every visible fiducial modelled, at its centre.
    std::vector<Vec2> found;
    for (const DecomposedFiducial& f : d.fiducials) found.push_back(f.model.centre);
    double worst = 0;
    for (const Vec2& p : truth.visible) {
      const double e = nearest(p, found);
      // At 2000 photons behind the torso one pixel's noise is about the sphere's contrast:
      // the centres scatter by ~1 px (Docs/Pose.md), found = within a quarter diameter, as the pose tests count them.
      EXPECT_LT(e, 0.25 * truth.diameter) << view << ": fiducial at " << p.transpose() << " not found";
      worst = std::max(worst, e);
    }
    // No false fiducials: everything kept is one of the frame's.
    for (const Vec2& p : found)
      EXPECT_LT(nearest(p, truth.all), 0.25 * truth.diameter) << view << ": false fiducial at " << p.transpose();

    // Closer to the truth: whole image, and where the artefacts are.
    cv::Mat where = v.sim.artifacts > 1e-4, dil;
    cv::dilate(where, dil, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
    const double before = test::psnrDb(v.sim.lineIntegral, v.sim.clean),
                 after = test::psnrDb(d.artifactFree, v.sim.clean);
    const double beforeA = test::psnrDb(v.sim.lineIntegral, v.sim.clean, dil);
    const double afterA = test::psnrDb(d.artifactFree, v.sim.clean, dil);
    std::cout << view << ": " << truth.visible.size() << " visible, " << d.fiducials.size() << " kept, "
              << d.seedsDropped << " seeds dropped, worst centre " << worst << " px, " << d.coilTraces.size()
              << " coil stretches, blur " << d.blurSigmaPx << " px; PSNR " << before << " -> " << after
              << " dB, in the artefacts' region " << beforeA << " -> " << afterA << " dB; flags";
    for (const auto& f : d.flags) std::cout << " " << f;
    std::cout << "\n";
    // Measured (2000 photons, this phantom): +0.05-0.06 dB over the image, +0.55-0.60 dB
    // where the artefacts are; one pixel's quantum noise (~0.25 behind the spine) is the
    // sphere's whole contrast, so most of the error is noise either way.
    EXPECT_GT(after - before, 0.03) << view;
    EXPECT_GT(afterA - beforeA, 0.4) << view;
    // The two parts add up to the input.
    EXPECT_LT(cv::norm(d.artifactFree + d.residual - v.sim.lineIntegral, cv::NORM_INF), 1e-5);

    // The detector on the residual finds the same spheres and nothing else.
    FiducialDetectionOptions det = o.detection;
    const std::vector<FiducialDetection> onResidual = detectFiducials(v.sim.lineIntegral, det, d.residual);
    std::vector<Vec2> detected;
    for (const auto& e : onResidual) detected.push_back(e.uv);
    for (const Vec2& p : truth.visible)
      EXPECT_LT(nearest(p, detected), 0.25 * truth.diameter) << view << ": residual misses " << p.transpose();
    for (const Vec2& p : detected)
      EXPECT_LT(nearest(p, truth.all), 0.25 * truth.diameter) << view << ": residual false at " << p.transpose();
  }
}

// The sphere model fitted on the simulated image from a start 1 px off the truth: the
// centre, the apparent size and the aluminium's line integral come back.
TEST(DecompositionSimulated, SphereFitsRecoverTheTrueProjections) {
  const FrameDefinition frame = test::bundledFrame();
  CaseScenario s;
  const test::DecompositionView v = test::simulateDecompositionView(s);
  const double f = v.cam.focalLengthPx().x();
  std::vector<double> errs, peaks;
  for (const Fiducial& fid : frame.fiducials) {
    const Vec3 p = transformPoint(v.poses.FGToSource, fid.center);
    SphereModel start;
    start.centre = v.cam.project(p) + Vec2(0.7, -0.7);
    start.radiusPx = 0.5 * fid.diameter * f / p.z() * 1.05;
    const SphereFit fit = fitSphereModel(v.sim.lineIntegral, start);
    const double e = (fit.model.centre - v.cam.project(p)).norm();
    std::cout << "id " << fid.id << " R " << 0.5 * fid.diameter * f / p.z() << " fit R " << fit.model.radiusPx
              << " sigma " << fit.model.sigmaPx << " peak " << fit.model.peak() << " err " << e << " noise "
              << fit.noise << (fit.converged ? "" : " NOT CONVERGED") << "\n";
    errs.push_back(e);
    peaks.push_back(fit.model.peak());
    EXPECT_LT(e, 0.25 * 2 * start.radiusPx / 1.05) << "id " << fid.id;
  }
  // The aluminium's line integral mu D = 0.062 / mm x 4 mm (the simulator's), the centres
  // at the noise's limit (the detector reaches ~1 px RMS on these images, Docs/Pose.md).
  std::sort(errs.begin(), errs.end());
  std::sort(peaks.begin(), peaks.end());
  EXPECT_LT(errs[errs.size() / 2], 1.0);
  EXPECT_NEAR(peaks[peaks.size() / 2], 0.062 * 4, 0.1 * 0.062 * 4);
}
